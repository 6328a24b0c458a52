# Variant plant: a stiffer roller set — 3x the rolling resistance and 3x the viscous loss
# (J/c = 10 s instead of 30 s: a roller with tighter bearings or a tyre at low pressure).
# Everything else as plant.yaml. Part of the issue-7 family.
base: ../plant.yaml
set:
  coms.rolling_friction: 1.5   # N m; 3x nominal 0.5
  coms.viscous: 0.09           # N m s/rad; 3x nominal 0.03 -> speed time constant 10 s
