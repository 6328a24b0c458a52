# Parameters of vehicle_can_adapter (ROS 2 parameter-file format): COMS CAN → vehicle/state.
# Declared with types, ranges and descriptions in components/vehicle_can_adapter
# (`ddcctl param describe vehicle_can_adapter <name>`). Relative paths are resolved against the
# working directory (the project root when started from bringup/).
vehicle_can_adapter:
  ros__parameters:
    transport: udp              # udp (cannelloni from plant_sim or a gateway) | socketcan (listen-only) | log
    interface: can0             # SocketCAN interface (transport: socketcan)
    udp:
      bind_host: 127.0.0.1      # receive-only: the adapter never sends a datagram
      port: 20000               # cannelloni's default port
      receive_buffer_bytes: 1048576  # SO_RCVBUF; a stalled reader loses datagrams once it is full
    log:
      file: ""                  # candump -L file (transport: log)
      interface: ""             # replay only this interface's records; "" = all
      rate: 1.0                 # 1 = as recorded; 0 = as fast as read
    dbc_file: config/coms.dbc
    checks_file: config/coms_checks.yaml   # rolling counters and checksums; "" = unchecked
    speed_signal: WHEEL_SPEED              # km/h, COMS_WHEEL_SPEED at 50 Hz
    accel_pedal_signal: ACCEL_PEDAL_POSITION
    accel_pedal_scale: 0.01                # % → 0..1
    motor_torque_signal: MOTOR_TORQUE      # Nm
    stale_timeout_s: 0.1        # s; 5 missed 50 Hz speed frames → valid = false, ERROR diagnostic
    accel_filter_tau_s: 0.1     # s; the 0.01 km/h quantization alone is 0.14 m/s² per 20 ms difference
    max_speed_kmh: 70.0         # km/h; above it a WHEEL_SPEED is implausible (governor 60 km/h): frame dropped
    max_accel_mps2: 10.0        # m/s²; a faster change since the last accepted speed (+ slack) is implausible
    speed_slack_kmh: 1.0        # km/h; quantization, noise and arrival jitter in that check
    speed_frame_period_s: -1.0  # s; each speed frame since the last accepted one allows this much time in
                                # that check, however bunched the arrivals; -1 = the DBC's GenMsgCycleTime (20 ms)
    watchdog_period_s: 0.02     # s; one frame period: stale is seen within timeout + 20 ms
