# The stack with DDS-Security, as bringup/sim_secure.launch.yaml runs it, one container per node:
#   scripts/make_security.sh --out keys [--days 365]          (in the project root)
#   docker compose -f docker/compose.yaml -f docker/compose.secure.yaml up --build
#   ddcctl --security keys topic list                          (the operator, from the host)
# An override of compose.yaml: the same services, each with its own identity. Every node's
# container mounts only its own enclave directory of the keystore, read-only: its certificate and
# private key, the CA certificate (identity and permissions CA), the signed governance and its
# own signed grant (scripts/make_security.sh copies the CA certificate and the governance into
# each enclave). No container sees another node's key, the operator's, or the CA's private key.
# The nodes turn security on from the ROS 2 variables, as under sim_secure.launch.yaml's
# security:=/var/lib/ddc/keys (test/static checks the two agree): each takes the enclave of its
# node name from ROS_SECURITY_KEYSTORE.
#   DDC_KEYSTORE  the keystore directory, relative to this file's directory (default ../keys)
# What differs from compose.yaml: discovery is SIMPLE (multicast on the `ddc` bridge network)
# instead of through the `discovery` server, because Fast DDS 2.9.1 has no secure discovery
# server (a plain server cannot relay the encrypted endpoint discovery); the server container
# still starts, unused.

x-ddc-security: &ddc-security
  ROS_SECURITY_ENABLE: "true"
  ROS_SECURITY_STRATEGY: Enforce
  ROS_SECURITY_KEYSTORE: /var/lib/ddc/keys
  ROS_DISCOVERY_SERVER: ""

services:
  plant_sim:
    environment: *ddc-security
    volumes:
      - ${DDC_KEYSTORE:-../keys}/enclaves/plant_sim:/var/lib/ddc/keys/enclaves/plant_sim:ro

  vehicle_can_adapter:
    environment: *ddc-security
    volumes:
      - ${DDC_KEYSTORE:-../keys}/enclaves/vehicle_can_adapter:/var/lib/ddc/keys/enclaves/vehicle_can_adapter:ro

  muscle_actuator_adapter:
    environment: *ddc-security
    volumes:
      - ${DDC_KEYSTORE:-../keys}/enclaves/muscle_actuator_adapter:/var/lib/ddc/keys/enclaves/muscle_actuator_adapter:ro

  dataset_recorder:
    environment: *ddc-security
    volumes:
      - ${DDC_KEYSTORE:-../keys}/enclaves/dataset_recorder:/var/lib/ddc/keys/enclaves/dataset_recorder:ro

  trainer:
    environment: *ddc-security
    volumes:
      - ${DDC_KEYSTORE:-../keys}/enclaves/trainer:/var/lib/ddc/keys/enclaves/trainer:ro

  controller:
    environment: *ddc-security
    volumes:
      - ${DDC_KEYSTORE:-../keys}/enclaves/controller:/var/lib/ddc/keys/enclaves/controller:ro

  foxglove_bridge:
    environment: *ddc-security
    volumes:
      - ${DDC_KEYSTORE:-../keys}/enclaves/foxglove_bridge:/var/lib/ddc/keys/enclaves/foxglove_bridge:ro

  lifecycle_manager:
    environment: *ddc-security
    volumes:
      - ${DDC_KEYSTORE:-../keys}/enclaves/lifecycle_manager:/var/lib/ddc/keys/enclaves/lifecycle_manager:ro
