# Simulated Musashi ankle + COMS accelerator pedal + COMS on a free roller (DESIGN §6).
# Loaded by ddc::plant::load_plant_params: every key is required, unknown keys are rejected,
# `--set section.key=value` overrides one (per-muscle lists: "[a,b,c]" or section.key[i]=v).
# Calibrated to the physics only (never to a controller's result); per-muscle lists are in the
# order tibialis_anterior, soleus, gastrocnemius. Angles: + = plantar flexion (pressing).
sim:
  dt: 0.001                  # s; 1 kHz fixed step: wire-ankle mode ~125 rad/s (worst case 275) -> omega*dt <= 0.27, inside semi-implicit Euler's bound of 2
  adapter_rate_hz: 100       # Hz; simulated muscle_actuator_adapter sends winch commands at 100 Hz (DESIGN §4)
  can_rate_hz: 50            # Hz; COMS wheel-speed CAN frame rate (DESIGN §4/§6)

ankle:
  inertia: 0.02              # kg m^2; Musashi foot + shoe about the ankle axis (~1 kg at ~0.12 m radius of gyration)
  damping: 1.5               # N m s/rad; joint + gear viscous loss, keeps the stiff wire modes damped
  coulomb: 0.2               # N m; bearing / sheath friction at the joint
  coulomb_eps: 0.05          # rad/s; tanh smoothing of the Coulomb term (~3 deg/s)
  limit_min_deg: -20.0       # deg; dorsiflexion hard stop (DESIGN §6)
  limit_max_deg: 55.0        # deg; plantar-flexion hard stop (DESIGN §6)
  limit_stiffness: 500.0     # N m/rad; hard stop as a stiff spring (~9 N m per degree of penetration)
  limit_damping: 2.0         # N m s/rad; hard-stop damping, applied only inside the stop

muscles:
  sign: [1, -1, -1]                      # +1 lengthens with plantar flexion: TA dorsiflexes; soleus and gastrocnemius plantarflex
  r0: [0.035, 0.045, 0.048]              # m; human-like ankle moment arms at theta = 0 (3.5-5 cm)
  r1: [-0.004, 0.005, 0.004]             # m/rad; moment arms vary by a few mm over the range (affine, DESIGN §6)
  l0: [0.40, 0.35, 0.55]                 # m; path lengths at theta = 0 (wire routed through the shank)
  pretension: [0.005555, 0.002, 0.002]   # m; adapter winds this much short of the table: 110 N in SOL/GAS, TA 306 N balances their torque at the contact angle (its arm is shorter)
  k_wire: 55000.0            # N/m; Dyneema ~500 N per 9 mm of stretch (DESIGN §6)
  c_wire: 200.0              # N s/m; wire/sheath internal damping (damping ratio ~0.3 of the wire-ankle mode with the joint damping)
  friction_h: 0.2            # 1; capstan routing friction e^(mu*phi), mu ~0.07 (Dyneema in PTFE-lined sheath) over ~170 deg of wrap -> x(1 +/- 0.2) by direction; gives ~2.4 deg lost motion on the pedal
  friction_len: 0.0005       # m; wire sliding over which the friction direction reverses (Dahl length, rate-independent)
  t_max: 800.0               # N; winch motor current limit -> tension saturation (winch back-drives above it)
  winch_tau: 0.04            # s; winch position-loop lag
  winch_vmax: 0.05           # m/s; winch speed limit under load (pulley radius x loaded motor speed)
  motor_ambient_c: 25.0      # degC; lab ambient temperature of the winch motors
  motor_temp_rise_c: 40.0    # degC; winding rise at continuous t_max (copper loss ~ tension^2), within a class-B motor's margin
  motor_thermal_tau: 300.0   # s; winding-to-ambient thermal time constant of a small servo motor

body_image_error:            # true geometry = nominal x (1 + r_scale), lengths + l_offset; the table uses the nominal one
  r_scale: [0.04, -0.05, 0.03]           # 1; moment arms off by 3-5 % (DESIGN §6 "a few %")
  l_offset: [0.0008, -0.0012, 0.0010]    # m; zero-posture path lengths off by ~1 mm (a few % of the ~35 mm excursion)

pedal:
  contact_deg: 12.0          # deg; ankle angle where the sole meets the pedal pad (the start posture)
  pad_deg: 0.5               # deg; sole + pad compression before the pedal leaves its rest stop (~1 mm at 0.12 m)
  travel_deg: 28.0           # deg; ankle rotation for full pedal stroke (~45 mm stroke at a ~0.1 m lever)
  preload_nm: 2.1            # N m; ~15 N return-spring preload x 0.14 m foot lever
  stiffness_nm_per_rad: 8.6  # N m/rad; return spring rises to ~45 N at the pad at full stroke
  friction_nm: 2.0           # N m; pedal hysteresis mechanism (+/- ~14 N at the pad, ~30 % of the return force)
  friction_len_deg: 0.3      # deg; stroke over which pedal friction reverses (Dahl length)
  stop_stiffness: 300.0      # N m/rad; pedal floor stop when pressed past full travel
  stop_damping: 1.0          # N m s/rad; floor-stop (carpet + pad) damping
  aps_deadzone: 0.03         # 1; accelerator position sensor reports 0 for the first 3 % of stroke

coms:
  torque_limit: 5.0          # N m; software torque limit at full map (DESIGN §6)
  map_deadzone: 0.10         # 1; APS fraction with no torque demand (creep-free accelerator map)
  map_gamma: 1.6             # 1; progressive accelerator map exponent
  delay: 0.5                 # s; APS filtering + ECU + CAN + inverter transport delay (COMS is sluggish)
  lag: 0.15                  # s; motor current/torque first-order lag
  inertia: 0.9               # kg m^2; 2 rear wheels (in-wheel motors) + 2 rollers referred to the torque axis
  wheel_radius: 0.26         # m; COMS 10-inch wheel with tyre
  rolling_friction: 0.5      # N m; tyre-on-roller rolling resistance + bearings
  viscous: 0.03              # N m s/rad; free roller: no air drag, only bearing grease drag -> J/c = 30 s speed time constant
  governor_kmh: 60.0         # km/h; COMS top speed is electronically limited to 60 km/h (torque has faded to 0 there)
  governor_band_kmh: 5.0     # km/h; fade band of the speed governor (full torque below 55 km/h)
  torque_rate_up: 3.33       # N m/s; inverter drivability (tip-in) ramp: full 5 N m in 1.5 s; torque falls unlimited
  regen_torque: 0.4          # N m; mild regeneration when the accelerator map is at zero
  regen_fade_kmh: 2.0        # km/h; regen fades out linearly below this speed (no reverse torque at standstill)

sensors:
  speed_quant_kmh: 0.01      # km/h; CAN speed signal resolution (DESIGN §6)
  speed_noise_kmh: 0.04      # km/h rms; wheel-speed pulse jitter
  speed_avg_s: 0.6           # s; ECU speed signal is a moving average of wheel pulses (low-speed resolution)
  speed_min_kmh: 0.5         # km/h; below this the wheel-speed sensor reports 0 (too few pulses)
  encoder_bits: 12           # bit; joint encoder resolution over 360 deg (DESIGN §6) -> 0.088 deg
  encoder_noise_deg: 0.05    # deg rms; encoder electrical noise
  tension_noise_n: 0.5       # N rms; load-cell amplifier noise (~0.1 % of a 500 N cell)
