# Variant plant: a wider accelerator dead zone — the APS reports 0 for the first 8 % of stroke
# and the map gives no torque below 18 % (another ECU calibration). Everything else as
# plant.yaml. Part of the issue-7 family.
base: ../plant.yaml
set:
  pedal.aps_deadzone: 0.08     # 1; nominal 0.03
  coms.map_deadzone: 0.18      # 1; nominal 0.10
