# talker_a is given a parameter it does not declare (a typo of rate_hz).
launch:
- node:
    exec: ddc_example_talker
    name: talker_a
    param:
    - name: rate_hzz
      value: "5.0"
