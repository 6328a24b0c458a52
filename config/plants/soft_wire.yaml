# Variant plant: softer, more frictional muscle wires — half the Dyneema stiffness (a longer
# or older wire) and 1.5x the routing friction (a sheath that lost its lining): more lost
# motion on command reversal. Everything else as plant.yaml. Part of the issue-7 family.
base: ../plant.yaml
set:
  muscles.k_wire: 27500.0      # N/m; half nominal 55 000 (~500 N per 18 mm)
  muscles.friction_h: 0.3      # 1; 1.5x nominal 0.2 (mu ~0.1 over ~170 deg of wrap)
