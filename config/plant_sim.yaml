# Parameters of plant_sim (ROS 2 parameter-file format): the simulated ankle + pedal + COMS
# behind the real interfaces (musashi/muscle_command in; musashi/muscle_state, COMS CAN frames and
# `clock` out). Declared with types, ranges and descriptions in components/plant_sim
# (`ddcctl param describe plant_sim <name>`). Relative paths are resolved against the working
# directory (the project root when started from bringup/). The rest of the stack runs on this
# node's `clock` with use_sim_time:=true. Every parameter but pedal_estop takes effect at the
# next configure.
plant_sim:
  ros__parameters:
    plant_file: config/plant.yaml   # the physics (DESIGN §6); every key required, validated at configure
    plant_set: []                   # "section.key=value" overrides, e.g. ["coms.delay=0.6"] for a variant plant
    seed: 1                         # 1; sensor-noise seed: the same seed and commands give the same run
    real_time_factor: 1.0           # 1; sim s per wall s: 1 = the stack sees real-time dynamics, >1 runs experiments faster
    start_time_s: 0.0               # s; sim time of the plant's t = 0 (ROS 2 sim clocks start at 0)
    clock_rate_hz: 1000.0           # Hz (sim time); one `clock` sample per 1 ms plant step (DESIGN §4), so sim-time timers resolve 1 ms
    muscle_state_rate_hz: 200.0     # Hz (sim time); Musashi's muscle_state rate (DESIGN §4); 5 plant steps per sample
    max_lag_s: 0.1                  # s (wall); 5 CAN periods behind schedule is a visible distortion: WARN with the achieved factor
    transport: udp                  # udp (cannelloni, to vehicle_can_adapter) | socketcan (a real/virtual bus) | log (candump -L)
    interface: can0                 # SocketCAN interface (transport: socketcan)
    udp:
      bind_host: 127.0.0.1          # datagrams leave from loopback: the whole stack runs on one host
      remote_host: 127.0.0.1        # vehicle_can_adapter's udp.bind_host
      remote_port: 20000            # vehicle_can_adapter's udp.port (cannelloni's default)
    log:
      file: ""                      # candump -L file, stamped with sim time (transport: log)
      interface: can0               # interface name in each log line (what the adapter's log.interface filters)
    dbc_file: config/coms.dbc       # the COMS bus the adapter decodes
    checks_file: config/coms_checks.yaml   # rolling counters + sum8_xor checksums, as the adapter checks them
    speed_signal: WHEEL_SPEED              # km/h, COMS_WHEEL_SPEED: one frame per plant speed frame (50 Hz)
    speed_status_signal: WHEEL_SPEED_STATUS        # 0 VALID, 1 BELOW_MIN_SPEED (the sensor reads 0)
    accel_pedal_signal: ACCEL_PEDAL_POSITION       # %, COMS_ACCEL_PEDAL
    accel_pedal_idle_signal: ACCEL_PEDAL_IDLE      # 1 while the APS is in its dead zone
    accel_pedal_scale: 0.01                        # % → 0..1, as vehicle_can_adapter's accel_pedal_scale
    motor_torque_signal: MOTOR_TORQUE              # Nm, COMS_MOTOR
    motor_torque_demand_signal: MOTOR_TORQUE_DEMAND  # Nm, the accelerator map's demand before delay and lag
    pedal_estop: false              # true releases the pedal (e-stop solenoid); settable at run time
