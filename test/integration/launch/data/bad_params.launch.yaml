# talker_b's parameter file is malformed (a node entry without ros__parameters).
launch:
- node:
    exec: ddc_example_talker
    name: talker_a
    args: "--activate"
- node:
    exec: ddc_example_talker
    name: talker_b
    param:
    - from: "$(dirname)/malformed.params.yaml"
