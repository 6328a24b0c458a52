# The stack with DDS-Security, as bringup/sim_secure.launch.yaml runs it, one container per node:
#   scripts/make_security.sh --out keys [--days 365]          (in the project root)
#   docker compose -f docker/compose.yaml -f docker/compose.secure.yaml up --build
# An override of compose.yaml: the same services, each with its own identity. Every node's
# container mounts only its own enclave directory of the keystore, read-only: its certificate and
# private key, the CA certificate (identity and permissions CA), the signed governance and its
# own signed grant (scripts/make_security.sh copies the CA certificate and the governance into
# each enclave). No container sees another node's key, the operator's, or the CA's private key.
# The nodes turn security on from the ROS 2 variables, as under sim_secure.launch.yaml's
# security:=/var/lib/ddc/keys (test/static checks the two agree): each takes the enclave of its
# node name from ROS_SECURITY_KEYSTORE.
#   DDC_KEYSTORE  the keystore directory, relative to this file's directory (default ../keys)
# What differs from compose.yaml: discovery. Fast DDS 2.9.1 has no secure discovery server (a
# plain one cannot relay the encrypted endpoint discovery), and the bridge network has no usable
# multicast, so every service has a fixed address and docker/fastdds_secure.xml lists them all
# as unicast initial peers (unicast-only discovery also keeps Fast DDS 2.9.1 from leaving a pair
# of secure participants unauthenticated: see that file). The `discovery` container still
# starts, unused.

x-ddc-security: &ddc-security
  ROS_SECURITY_ENABLE: "true"
  ROS_SECURITY_STRATEGY: Enforce
  ROS_SECURITY_KEYSTORE: /var/lib/ddc/keys
  ROS_DISCOVERY_SERVER: ""
  FASTRTPS_DEFAULT_PROFILES_FILE: /opt/ddc/share/ddc/docker/fastdds_secure.xml

services:
  plant_sim:
    environment: *ddc-security
    networks:
      ddc:
        ipv4_address: 10.211.11.11
    volumes:
      - ${DDC_KEYSTORE:-../keys}/enclaves/plant_sim:/var/lib/ddc/keys/enclaves/plant_sim:ro

  vehicle_can_adapter:
    environment: *ddc-security
    networks:
      ddc:
        ipv4_address: 10.211.11.10
    volumes:
      - ${DDC_KEYSTORE:-../keys}/enclaves/vehicle_can_adapter:/var/lib/ddc/keys/enclaves/vehicle_can_adapter:ro

  muscle_actuator_adapter:
    environment: *ddc-security
    networks:
      ddc:
        ipv4_address: 10.211.11.12
    volumes:
      - ${DDC_KEYSTORE:-../keys}/enclaves/muscle_actuator_adapter:/var/lib/ddc/keys/enclaves/muscle_actuator_adapter:ro

  dataset_recorder:
    environment: *ddc-security
    networks:
      ddc:
        ipv4_address: 10.211.11.13
    volumes:
      - ${DDC_KEYSTORE:-../keys}/enclaves/dataset_recorder:/var/lib/ddc/keys/enclaves/dataset_recorder:ro

  trainer:
    environment: *ddc-security
    networks:
      ddc:
        ipv4_address: 10.211.11.14
    volumes:
      - ${DDC_KEYSTORE:-../keys}/enclaves/trainer:/var/lib/ddc/keys/enclaves/trainer:ro

  controller:
    environment: *ddc-security
    networks:
      ddc:
        ipv4_address: 10.211.11.15
    volumes:
      - ${DDC_KEYSTORE:-../keys}/enclaves/controller:/var/lib/ddc/keys/enclaves/controller:ro

  foxglove_bridge:
    environment: *ddc-security
    networks:
      ddc:
        ipv4_address: 10.211.11.16
    volumes:
      - ${DDC_KEYSTORE:-../keys}/enclaves/foxglove_bridge:/var/lib/ddc/keys/enclaves/foxglove_bridge:ro

  lifecycle_manager:
    environment: *ddc-security
    networks:
      ddc:
        ipv4_address: 10.211.11.17
    volumes:
      - ${DDC_KEYSTORE:-../keys}/enclaves/lifecycle_manager:/var/lib/ddc/keys/enclaves/lifecycle_manager:ro
