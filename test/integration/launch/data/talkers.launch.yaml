# Two example talkers for the launcher's integration tests. Executables resolve through
# DDC_EXEC_PATH or the build tree.
launch:
- arg:
    name: rate
    default: "5.0"
    description: "rate_hz of talker_a"
- arg:
    name: respawn_b
    default: "false"
- arg:
    name: output_b
    default: "log"
- node:
    pkg: ddc_core
    exec: ddc_example_talker
    name: talker_a
    output: screen
    param:
    - name: rate_hz
      value: "$(var rate)"
    args: "--activate"
- node:
    exec: ddc_example_talker
    name: talker_b
    output: "$(var output_b)"
    respawn: "$(var respawn_b)"
    respawn_delay: "0.2"
    param:
    - from: "$(dirname)/talker_b.params.yaml"
