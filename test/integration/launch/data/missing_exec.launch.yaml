# A launch file whose second node names an executable that does not exist.
launch:
- node:
    exec: ddc_example_talker
    name: talker_ok
- node:
    exec: no_such_talker
    name: talker_missing
