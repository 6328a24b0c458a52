# Variant plant: a more sluggish drivetrain — longer transport delay and a gentler tip-in ramp
# (an older inverter / ECU firmware), everything else as plant.yaml.
base: ../plant.yaml
set:
  coms.delay: 0.8            # s; nominal 0.5
  coms.torque_rate_up: 1.67  # N m/s; full 5 N m in 3 s instead of 1.5 s
