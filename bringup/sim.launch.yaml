# The whole stack against the simulator, on sim time (ROS 2 YAML launch format):
#   ddc_launch bringup/sim.launch.yaml [real_time_factor:=10] [domain_id:=0] [ddc_config:=paper|best] [foxglove_port:=8765]
# plant_sim stands in for the car and the robot behind the real interfaces (COMS CAN frames over
# UDP loopback, Musashi's muscle topics) and publishes `clock`; every other node runs on that clock
# (use_sim_time). Timeouts that guard a wall-clock delay (stale data, the muscle adapter's
# deadman, the recorder's max age) are multiplied by sim_timeout_scale = real_time_factor, so each
# keeps the wall time its parameter file gives it at any factor. The lifecycle manager configures
# and activates the nodes in the order of node_names; a node that dies is respawned by the
# launcher and brought back by the manager with its run-time parameter values.
launch:
- arg:
    name: real_time_factor
    default: "10.0"
    description: "sim seconds per wall second (1 = real time)"
- arg:
    name: domain_id
    default: "$(env ROS_DOMAIN_ID 0)"
    description: "ROS_DOMAIN_ID of every node"
- arg:
    name: ddc_config
    default: "paper"
    description: "paper | best: config/ddc_<ddc_config>.yaml over config/controller.yaml"
- arg:
    name: data_dir
    default: "out/stack"
    description: "datasets/ and models/ go here (relative to the launcher's working directory)"
- arg:
    name: seed
    default: "1"
    description: "plant sensor-noise seed"
- arg:
    name: can_port
    default: "20000"
    description: "UDP port of the CAN-over-UDP link from plant_sim to vehicle_can_adapter (cannelloni's default); one per stack on a host"
- arg:
    name: clock_rate_hz
    default: "200.0"
    description: "`clock` samples per sim second; 200 (5 ms) resolves every timer of the stack (20 ms safety tick) at a fifth of the CPU of 1 kHz"
- arg:
    name: foxglove_port
    default: "8765"
    description: "TCP port of foxglove_bridge's WebSocket server (ws://localhost:8765 in Foxglove); 0 = an ephemeral one, logged"
- arg:
    name: startup_timeout_s
    default: "30.0"
    description: "lifecycle_manager's bound on each call to a node (its transition_timeout_s): a node whose services have not appeared by then fails the startup; raise it where discovery is slow (DDS-Security handshakes on a loaded or sanitized build)"
- arg:
    name: discovery_server
    default: "false"
    description: "true: a Fast DDS discovery server (127.0.0.1:11811) instead of multicast discovery"
- let:
    name: config
    value: "$(dirname)/../config"
- set_env:
    name: ROS_DOMAIN_ID
    value: "$(var domain_id)"
# Discovery without multicast (a compose bridge, a network without multicast routes): a Fast DDS
# discovery server first (so it stops last), and every node a client of it.
- executable:
    cmd: "fast-discovery-server -i 0 -l 127.0.0.1 -p 11811"
    name: discovery_server
    if: "$(var discovery_server)"
- set_env:
    name: ROS_DISCOVERY_SERVER
    value: "127.0.0.1:11811"
    if: "$(var discovery_server)"

- node:
    exec: plant_sim
    name: plant_sim
    output: screen
    respawn: "false"
    param:
    - from: "$(var config)/plant_sim.yaml"
    - name: real_time_factor
      value: "$(var real_time_factor)"
    - name: seed
      value: "$(var seed)"
    - name: clock_rate_hz
      value: "$(var clock_rate_hz)"
    - name: max_catch_up_s
      value: "0.02"
    - name: udp.remote_port
      value: "$(var can_port)"
- node:
    exec: vehicle_can_adapter
    name: vehicle_can_adapter
    output: screen
    respawn: "true"
    respawn_delay: "0.5"
    param:
    - from: "$(var config)/vehicle_can_adapter.yaml"
    - name: use_sim_time
      value: "true"
    - name: sim_timeout_scale
      value: "$(var real_time_factor)"
    - name: udp.port
      value: "$(var can_port)"
- node:
    exec: muscle_actuator_adapter
    name: muscle_actuator_adapter
    output: screen
    respawn: "true"
    respawn_delay: "0.5"
    param:
    - from: "$(var config)/muscle_actuator_adapter.yaml"
    - name: use_sim_time
      value: "true"
    - name: sim_timeout_scale
      value: "$(var real_time_factor)"
- node:
    exec: dataset_recorder
    name: dataset_recorder
    output: screen
    respawn: "true"
    respawn_delay: "0.5"
    param:
    - from: "$(var config)/dataset_recorder.yaml"
    - name: use_sim_time
      value: "true"
    - name: sim_timeout_scale
      value: "$(var real_time_factor)"
    - name: auto_start
      value: "false"
    - name: root_dir
      value: "$(var data_dir)/datasets"
- node:
    exec: trainer
    name: trainer
    output: screen
    respawn: "true"
    respawn_delay: "0.5"
    param:
    - from: "$(var config)/trainer.yaml"
    - name: use_sim_time
      value: "true"
    - name: sim_timeout_scale
      value: "$(var real_time_factor)"
    - name: model_dir
      value: "$(var data_dir)/models"
- node:
    exec: controller
    name: controller
    output: screen
    respawn: "true"
    respawn_delay: "0.5"
    param:
    - from: "$(var config)/controller.yaml"
    - from: "$(var config)/ddc_$(var ddc_config).yaml"
    - name: use_sim_time
      value: "true"
    - name: sim_timeout_scale
      value: "$(var real_time_factor)"
# The Foxglove WebSocket bridge (loopback only, config/foxglove_bridge.yaml): a live view of every
# topic, the nodes' parameters and their Trigger/Record/Train services. Managed last, so a port
# already in use fails only the bridge's activation, after the control stack is up.
- node:
    exec: foxglove_bridge
    name: foxglove_bridge
    output: screen
    respawn: "true"
    respawn_delay: "0.5"
    param:
    - from: "$(var config)/foxglove_bridge.yaml"
    - name: use_sim_time
      value: "true"
    - name: port
      value: "$(var foxglove_port)"
- node:
    exec: lifecycle_manager
    name: lifecycle_manager
    output: screen
    param:
    - name: node_names
      value: [plant_sim, vehicle_can_adapter, muscle_actuator_adapter, dataset_recorder, trainer, controller, foxglove_bridge]
    - name: autostart
      value: "true"
    - name: bond_timeout_s
      value: "1.0"
    - name: transition_timeout_s
      value: "$(var startup_timeout_s)"
