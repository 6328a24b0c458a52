# Rolling counters and checksums of the COMS bus (config/coms.dbc), checked by every decoder
# (vehicle_can_adapter, ddc_can --checks) and filled by every encoder (plant_sim).
# Kept beside the DBC rather than in DBC attributes because a check is the receiver's policy:
# the same file format applies it to vendor databases we must not edit (opendbc does the same
# in code). Algorithms: sum8_xor (COMS, see ddc/can/checks.hpp), toyota_sum, none.
checks:
  - message: COMS_WHEEL_SPEED
    counter_signal: WHEEL_SPEED_COUNTER
    checksum_signal: WHEEL_SPEED_CHECKSUM
    checksum: sum8_xor
  - message: COMS_ACCEL_PEDAL
    counter_signal: ACCEL_PEDAL_COUNTER
    checksum_signal: ACCEL_PEDAL_CHECKSUM
    checksum: sum8_xor
  - message: COMS_MOTOR
    counter_signal: MOTOR_COUNTER
    checksum_signal: MOTOR_CHECKSUM
    checksum: sum8_xor
