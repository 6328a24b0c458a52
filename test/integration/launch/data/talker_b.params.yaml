talker_b:
  ros__parameters:
    prefix: "bee"
    rate_hz: 2.0
