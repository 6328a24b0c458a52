talker_b:
  rate_hz: 2.0
