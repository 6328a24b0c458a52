# Issue 12 item 3 candidate (docs/results/robust_ddc.md): config/ddc_best.yaml unchanged, plus active
# acquisition: the exploration's last third (20 s of the same 60 s budget) goes, in dwells of 5 s, to the
# levels near the run targets (5 and 10 km/h, +-20 %) where the 3-member ensemble trained on the first
# 40 s disagrees most. The final model is trained on all 60 s, as before.
# One overlay over experiment.yaml and controller.yaml (the family file takes one overlay per configuration).
ddc_experiment:
  ros__parameters:
    exploration:
      mode: scheduled          # the Random rule following a schedule that visits standstill, low and high speeds
      active:
        enabled: true          # the budget's last part where the first part's ensemble disagrees most
    training:
      past_commands: 5         # K = 5 commands (1 s) before tick t in the initial state: the drivetrain's 0.5 s delay and tip-in ramp
      past_speeds: 5           # M = 5 speeds (1 s) before tick t: the speed trend the 4-value state cannot hold
      delta_output: true       # predict s_{t+k} - v_t: the network learns the change, not the level
      ensemble_members: 3      # round 3: the optimizer uses the mean of 3 networks (seeds 6-15: no run that never converges, 3 instead of 6 over 10 s)
controller:
  ros__parameters:
    ddc:
      alpha: 100.0             # smoothness weight (paper 30): of 10, 30, 100 on seeds 6-10, the least overshoot at the same speed
      offset_correction: true  # add the model's bias, estimated from its own prediction error
      offset:
        per_step: true         # an offset per horizon step: the failing models' error grows from 0.3 km/h at 1 step to 1-1.7 at 30
        ki_per_s: 0.3          # 1/s; integral on the tracking error removes the steady error the residual cannot explain
        integrate_within_fraction: 0.2  # 1; integrate only within 20 % of the target: no windup while rising from rest
