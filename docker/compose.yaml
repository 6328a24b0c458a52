# The stack of bringup/sim.launch.yaml, one container per node, all from one image:
#   docker compose -f docker/compose.yaml up --build
#   docker compose -f docker/compose.yaml exec controller ddcctl topic list
# The same executables, parameter files and overrides as the launch file (test/static checks that),
# with the launch arguments as environment variables: REAL_TIME_FACTOR (10.0), SEED (1),
# CLOCK_RATE_HZ (200.0), CAN_PORT (20000), FOXGLOVE_PORT (8765), STARTUP_TIMEOUT_S (30.0), DDC_CONFIG (paper | best), ROS_DOMAIN_ID (0). What differs from the launch file, because the
# nodes are on a bridge network instead of one host:
# - discovery goes through a Fast DDS discovery server (the `discovery` service; Fast DDS resolves
#   the host name in ROS_DISCOVERY_SERVER), and only over UDPv4: containers share no /dev/shm;
# - CAN over UDP goes from plant_sim to vehicle_can_adapter's fixed address on the `ddc` network
#   (the CAN UDP transport takes IPv4 addresses, not host names);
# - datasets and models are named volumes under /var/lib/ddc (the launch file's data_dir).
# The lifecycle manager configures and activates the nodes in order, as under ddc_launch; nodes
# the launch file respawns restart on failure.

x-ddc-environment: &ddc-environment
  ROS_DOMAIN_ID: "${ROS_DOMAIN_ID:-0}"
  ROS_DISCOVERY_SERVER: "discovery:11811"
  FASTRTPS_DEFAULT_PROFILES_FILE: /opt/ddc/share/ddc/docker/fastdds_udp.xml

x-ddc-build: &ddc-build
  context: ..
  dockerfile: docker/Dockerfile

# Nodes start once the server listens, so that no node's first discovery messages go to a port
# nobody has bound yet.
x-ddc-depends-on: &ddc-depends-on
  discovery:
    condition: service_healthy

services:
  discovery:
    build: *ddc-build
    image: ddc-drive:latest
    init: true
    command: [fast-discovery-server, -i, "0", -l, 0.0.0.0, -p, "11811"]
    networks: [ddc]
    healthcheck:  # UDP port 11811 (0x2E23) bound
      test: ["CMD-SHELL", "grep -q ':2E23 ' /proc/net/udp"]
      interval: 1s
      timeout: 1s
      retries: 30

  plant_sim:
    build: *ddc-build
    image: ddc-drive:latest
    init: true
    environment: *ddc-environment
    depends_on: *ddc-depends-on
    networks: [ddc]
    command:
      - plant_sim
      - --params-file
      - config/plant_sim.yaml
      - -p
      - real_time_factor:=${REAL_TIME_FACTOR:-10.0}
      - -p
      - seed:=${SEED:-1}
      - -p
      - clock_rate_hz:=${CLOCK_RATE_HZ:-200.0}
      - -p
      - max_catch_up_s:=0.02
      - -p
      - udp.bind_host:=0.0.0.0
      - -p
      - udp.remote_host:=10.211.11.10
      - -p
      - udp.remote_port:=${CAN_PORT:-20000}

  vehicle_can_adapter:
    build: *ddc-build
    image: ddc-drive:latest
    init: true
    restart: on-failure
    environment: *ddc-environment
    depends_on: *ddc-depends-on
    networks:
      ddc:
        ipv4_address: 10.211.11.10
    command:
      - vehicle_can_adapter
      - --params-file
      - config/vehicle_can_adapter.yaml
      - -p
      - use_sim_time:=true
      - -p
      - sim_timeout_scale:=${REAL_TIME_FACTOR:-10.0}
      - -p
      - udp.port:=${CAN_PORT:-20000}
      - -p
      - udp.bind_host:=0.0.0.0

  muscle_actuator_adapter:
    build: *ddc-build
    image: ddc-drive:latest
    init: true
    restart: on-failure
    environment: *ddc-environment
    depends_on: *ddc-depends-on
    networks: [ddc]
    command:
      - muscle_actuator_adapter
      - --params-file
      - config/muscle_actuator_adapter.yaml
      - -p
      - use_sim_time:=true
      - -p
      - sim_timeout_scale:=${REAL_TIME_FACTOR:-10.0}

  dataset_recorder:
    build: *ddc-build
    image: ddc-drive:latest
    init: true
    restart: on-failure
    environment: *ddc-environment
    depends_on: *ddc-depends-on
    networks: [ddc]
    volumes:
      - datasets:/var/lib/ddc/datasets
    command:
      - dataset_recorder
      - --params-file
      - config/dataset_recorder.yaml
      - -p
      - use_sim_time:=true
      - -p
      - sim_timeout_scale:=${REAL_TIME_FACTOR:-10.0}
      - -p
      - auto_start:=false
      - -p
      - root_dir:=/var/lib/ddc/datasets

  trainer:
    build: *ddc-build
    image: ddc-drive:latest
    init: true
    restart: on-failure
    environment: *ddc-environment
    depends_on: *ddc-depends-on
    networks: [ddc]
    volumes:
      - datasets:/var/lib/ddc/datasets
      - models:/var/lib/ddc/models
    command:
      - trainer
      - --params-file
      - config/trainer.yaml
      - -p
      - use_sim_time:=true
      - -p
      - sim_timeout_scale:=${REAL_TIME_FACTOR:-10.0}
      - -p
      - model_dir:=/var/lib/ddc/models

  controller:
    build: *ddc-build
    image: ddc-drive:latest
    init: true
    restart: on-failure
    environment: *ddc-environment
    depends_on: *ddc-depends-on
    networks: [ddc]
    command:
      - controller
      - --params-file
      - config/controller.yaml
      - --params-file
      - config/ddc_${DDC_CONFIG:-paper}.yaml
      - -p
      - use_sim_time:=true
      - -p
      - sim_timeout_scale:=${REAL_TIME_FACTOR:-10.0}

  # Published on the host's loopback only, as the launch file binds it; inside the container it
  # must listen on every interface to be reachable through the port mapping.
  foxglove_bridge:
    build: *ddc-build
    image: ddc-drive:latest
    init: true
    restart: on-failure
    environment: *ddc-environment
    depends_on: *ddc-depends-on
    networks: [ddc]
    ports:
      - "127.0.0.1:${FOXGLOVE_PORT:-8765}:${FOXGLOVE_PORT:-8765}"
    command:
      - foxglove_bridge
      - --params-file
      - config/foxglove_bridge.yaml
      - -p
      - use_sim_time:=true
      - -p
      - port:=${FOXGLOVE_PORT:-8765}
      - -p
      - address:=0.0.0.0

  lifecycle_manager:
    build: *ddc-build
    image: ddc-drive:latest
    init: true
    environment: *ddc-environment
    depends_on: *ddc-depends-on
    networks: [ddc]
    command:
      - lifecycle_manager
      - -p
      - "node_names:=[plant_sim, vehicle_can_adapter, muscle_actuator_adapter, dataset_recorder, trainer, controller, foxglove_bridge]"
      - -p
      - autostart:=true
      - -p
      - bond_timeout_s:=1.0
      - -p
      - transition_timeout_s:=${STARTUP_TIMEOUT_S:-30.0}

networks:
  ddc:
    ipam:
      config:
        - subnet: 10.211.11.0/24

volumes:
  datasets:
  models:
