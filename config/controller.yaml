# Parameters of the controller (ROS 2 parameter-file format, node `controller`): the single
# source of gains for ddc_experiment and the controller node. Declared, with types, ranges
# and descriptions, in components/controller (declare_controller_params and, for the node-only
# keys at the top, declare_controller_node_parameters); unknown keys are rejected.
controller:
  ros__parameters:
    # --- the controller node only (ddc_experiment checks but ignores these) ---
    mode: idle                 # idle | random | pid1 | pid2 | ddc | scheduled | spc | deepc | active; switchable at run time (ddc needs a model, active an ensemble, spc/deepc predictive.data_file)
    target_kmh: 0.0            # km/h; constant target until controller/target sends a profile (0: a cold start asks for nothing)
    target_max_kmh: 20.0       # km/h; highest target accepted: twice the experiment's 10 km/h, far below the 60 km/h governor
    model_file: ""             # DDC-Net model to load at configure; "" = wait for trainer/model
    joint_name: ankle_pitch    # the joint of musashi/joint_command and musashi/joint_state (muscle adapter's name)
    stale_timeout_s: 0.3       # s; no vehicle/state for 0.3 s (15 missed 50 Hz samples) is a fault: release
    joint_state_timeout_s: 0.3 # s; no joint_state for 0.3 s (30 missed 100 Hz samples) is a fault: release
    release_rate_dps: 200.0    # deg/s; release ramp towards u_min_deg: from u_max 50 deg it takes 0.25 s
    safety_rate_hz: 50.0       # Hz; staleness check and ramp update every 20 ms, so detection never waits for a 5 Hz tick
    arm_on_activate: false     # true only for simulations/tests: a cold-started controller waits for controller/rearm
    # Mode scheduled (beyond the paper, DESIGN §5): the Random rule (random.* below) along a
    # seeded target schedule; the values are control::ScheduledExplorer's defaults, the same as
    # experiment.yaml's exploration.schedule.*. At budget_s the node goes idle by itself.
    schedule:
      levels_kmh: [0.0, 2.0, 5.0, 10.0, 15.0]  # km/h; standstill, creep, low and the high speeds the evaluation targets (<= target_max_kmh)
      dwell_min_s: 4.0         # s; each level held U(4, 6) s: 20-30 ticks at 5 Hz, enough for the rule to settle near it
      dwell_max_s: 6.0         # s
      dwell_per_kmh_s: 0.4     # s per km/h; the rule drifts 2.5 deg/s, so high levels get longer (15 km/h: +6 s)
      rest_s: 2.0              # s; target 0 after every non-zero level, so the next episode starts from rest
      budget_s: 60.0           # s; the paper's data budget (300 samples at 5 Hz), then idle
      seed: 1                  # level order and dwell times; a fixed seed makes a run repeatable
      release_at_rest: true    # the foot leaves the throttle at each rest (command to random.initial_deg) and the car coasts
      level_start_deg_per_kmh: 1.5  # deg per km/h; command restart at a level below the reference plant's ~2, so the rule climbs the rest
    # Mode active (issue 12 item 3, beyond the paper): more data where the loaded model (an ensemble,
    # e.g. trained on a scheduled exploration) is unsure. Dwells of dwell_s, each at the level within
    # +-neighborhood of a target where the members disagree most (discounted by earlier dwells there),
    # the Random rule restarting from the model's own steady-state command; at budget_s, idle.
    active:
      targets_kmh: [5.0, 10.0]  # km/h; the task's targets (the evaluation's), each candidate within target_max_kmh
      levels_per_target: 5     # candidates per target: 0.8, 0.9, 1.0, 1.1, 1.2 x the target
      neighborhood: 0.2        # 1; candidates within +-20 % of each target
      dwell_s: 5.0             # s; one dwell at the chosen level (25 ticks)
      probes: 16               # random command sequences around the level's steady-state command per candidate
      seed: 1                  # the probe sequences
      budget_s: 20.0           # s; ddc_experiment's exploration.active: the last third of 60 s, then idle

    # --- shared with ddc_experiment ---
    control_rate_hz: 5.0       # Hz; t_interval = 0.2 s (DESIGN §5)
    u_min_deg: 0.0             # deg; ankle pitch command range of every mode (DESIGN §5)
    u_max_deg: 50.0            # deg

    # PID gains: the result of tune-pid on the nominal plant (config/plant.yaml), written
    # here unchanged from its output (tuned_gains.yaml) by:
    #   ddc_experiment tune-pid --out /tmp/tune_nominal
    # (seed 1, experiment.yaml's protocol; 174 gain sets x 2 targets x 3 noise realisations
    # x 40 s per PID = 41760 s = 11.6 h of robot time each, against 60 s of exploration for DDC).
    # Re-run it whenever plant.yaml or the protocol changes; do not hand-tune.
    pid1:
      kp: 3.537619283708793    # deg per km/h
      ki: 0.9791492570700817   # deg per km/h s
      kd: 1.8258706362741892   # deg per km/h/s, on -dv/dt
      offset_deg: 12.0         # deg; output bias = the pedal contact angle (plant.yaml pedal.contact_deg)
      derivative_tau_s: 0.4    # s; low-pass of dv/dt
      slew_rate_dps: 0.0       # deg/s; 0 = no slew limit
    pid2:
      kp: 1.499788418664912    # deg/s per km/h/s
      kd: 2.659147948472493    # deg per km/h/s
      t_delay_s: 0.7208434242404262  # s; a_target = (v_target - v) / t_delay
      initial_deg: 12.0        # deg; command at reset = the pedal contact angle

    random:                    # exploration rule (DESIGN §5)
      step_min_deg: -1.0       # deg; increment U(-1, 2) deg, towards the target
      step_max_deg: 2.0        # deg
      initial_deg: 12.0        # deg; the pedal contact angle
      seed: 1                  # ddc_experiment replaces it with one derived from its --seed

    ddc:                       # DDC-Net control step, the paper's values (DESIGN §5)
      n_batch: 10              # noisy copies of the warm start
      delta_u_batch_deg: 5.0   # deg; their noise half-width
      n1: 10                   # stage-1 updates
      beta1_deg: 3.0           # deg; stage-1 step
      n2: 20                   # stage-2 updates
      beta2_deg: 0.5           # deg; stage-2 step
      alpha: 30.0              # smoothness weight (u in rad, v in km/h)
      seed: 1                  # ddc_experiment replaces it with one derived from its --seed
      # Beyond the paper (DESIGN §5), off so the faithful method stays measurable: add the
      # model's bias, estimated from its own prediction error, to its predictions in the loss.
      offset_correction: false
      # Beyond the paper, off: track a reference trajectory from the measured speed to the
      # target with this time constant instead of the step target (predictive functional control).
      reference_time_constant_s: 0.0  # s; 0 = the paper's step target
      offset:
        time_constant_s: 2.0   # s; residual low-pass (a fast one lets acceleration transients through)
        max_offset_kmh: 3.0    # km/h; bound of the estimate (the study saw 0.5-3 km/h of model bias)
        prediction_lag_ticks: 1  # residual against the 1-step-ahead prediction
        ki_per_s: 0.0          # 1/s; integral on the tracking error, 0 = off
        max_integral_kmh: 2.0  # km/h
        integrate_within_fraction: 0.0  # 1; integrate only within this fraction of the target (anti-windup during the rise), 0 = always
        per_step: false        # true: an offset per horizon step, each from its own k-step residual (a bias that grows along the horizon)
      # Beyond the paper (issue 12), off: penalise the ensemble members' disagreement in the loss.
      risk_weight: 0.0         # 1; weight of the members' prediction variance, 0 = off
      trust:                   # issue 12, off: blend towards a PI through the model's steady-state inverse while unsure
        enabled: false
        close_above_kmh: 1.0   # km/h; uncertainty (spread + residual) above which the gate closes
        open_below_kmh: 0.5    # km/h; below which it opens again (hysteresis)
        blend_time_s: 1.0      # s; DDC -> fallback (or back) over this time
        spread_weight: 1.0     # 1; weight of the rms ensemble spread
        residual_weight: 1.0   # 1; weight of the filtered |k-step residual|
        residual_lag_ticks: 10 # k of the k-step residual (2 s at 5 Hz)
        residual_time_constant_s: 1.0  # s; low-pass of |residual|
        fallback_kp: 1.0       # km/h per km/h; fallback PI, through the model's steady-state command
        fallback_ki_per_s: 1.0 # 1/s
        fallback_max_integral_kmh: 20.0  # km/h
      adapt:                   # issue 12 item 4, off: fast online adaptation of the model during a run
        enabled: false
        period_s: 1.0          # s; an update every second of controller time
        window_s: 15.0         # s; newest rows an update uses (training + held-out)
        holdout_s: 3.0         # s; newest rows held out: the update is used only if it predicts them better
        min_known_steps: 3     # a window counts with >= 3 known target steps (its future is partly not there yet)
        min_windows: 5         # fewer training or held-out windows: no update
        steps: 5               # gradient steps per update, from the current weights
        learning_rate: 0.1     # step size on the standardized masked MSE
        max_step_norm: 0.1     # L2 bound of each step's parameter change, per member
        margin: 0.0            # relative held-out improvement needed
