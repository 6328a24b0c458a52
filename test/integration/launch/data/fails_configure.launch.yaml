# talker_bad cannot configure: its topic is not a valid topic name. It is started with
# --activate, so it exits 1, and the launch stops (it does not respawn).
launch:
- node:
    exec: ddc_example_talker
    name: talker_ok
- node:
    exec: ddc_example_talker
    name: talker_bad
    args: "--activate"
    param:
    - name: topic
      value: "not a topic!"
