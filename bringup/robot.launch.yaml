# The stack on the real car and robot (ROS 2 YAML launch format), on wall time:
#   ddc_launch bringup/robot.launch.yaml [can_interface:=can0] [domain_id:=0] [ddc_config:=paper|best]
# vehicle_can_adapter listens (listen-only SocketCAN: it never sends on the car's bus) to the
# COMS frames on can_interface; muscle_actuator_adapter talks to Musashi's muscle driver over
# musashi/muscle_command and musashi/muscle_state. No plant_sim, no `clock`: every node runs on the
# wall clock and every timeout is the one of its parameter file. The controller starts
# DISARMED: nothing presses the pedal until an operator calls controller/rearm.
launch:
- arg:
    name: can_interface
    default: "can0"
    description: "SocketCAN interface of the COMS bus"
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
    default: "out/robot"
    description: "datasets/ and models/ go here (relative to the launcher's working directory)"
- let:
    name: config
    value: "$(dirname)/../config"
- set_env:
    name: ROS_DOMAIN_ID
    value: "$(var domain_id)"

- node:
    exec: vehicle_can_adapter
    name: vehicle_can_adapter
    output: screen
    respawn: "true"
    respawn_delay: "0.5"
    param:
    - from: "$(var config)/vehicle_can_adapter.yaml"
    - name: transport
      value: "socketcan"
    - name: interface
      value: "$(var can_interface)"
- node:
    exec: muscle_actuator_adapter
    name: muscle_actuator_adapter
    output: screen
    respawn: "true"
    respawn_delay: "0.5"
    param:
    - from: "$(var config)/muscle_actuator_adapter.yaml"
- node:
    exec: dataset_recorder
    name: dataset_recorder
    output: screen
    respawn: "true"
    respawn_delay: "0.5"
    param:
    - from: "$(var config)/dataset_recorder.yaml"
    - name: source
      value: "robot"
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
- node:
    exec: lifecycle_manager
    name: lifecycle_manager
    output: screen
    param:
    - name: node_names
      value: [vehicle_can_adapter, muscle_actuator_adapter, dataset_recorder, trainer, controller]
    - name: autostart
      value: "true"
    - name: bond_timeout_s
      value: "1.0"
