# Variant plant: noisier sensors — 4x the wheel-speed jitter, 1 km/h minimum detectable speed
# (fewer wheel pulses) and 4x the encoder noise. Everything else as plant.yaml. Part of the
# issue-7 family.
base: ../plant.yaml
set:
  sensors.speed_noise_kmh: 0.16  # km/h rms; 4x nominal 0.04
  sensors.speed_min_kmh: 1.0     # km/h; nominal 0.5
  sensors.encoder_noise_deg: 0.2 # deg rms; 4x nominal 0.05
