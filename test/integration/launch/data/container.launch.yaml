# Two example talkers composed in one ddc_container, which respawns: its nodes are loaded again.
launch:
- node_container:
    exec: ddc_container
    name: box
    respawn: "true"
    respawn_delay: "0.2"
    composable_node:
    - plugin: ddc::examples::Talker
      name: talker_c
      param:
      - name: rate_hz
        value: "4.0"
    - plugin: ddc::examples::Talker
      name: talker_d
