# Issue 12 item 3 (docs/results/robust_ddc.md): the ONE evaluation (seeds 1-5) of the active-acquisition
# round scored on development seeds 6-10 in config/family_robust_active_dev.yaml (the same plants, table,
# controller and protocol; per-plant re-tuned PID from tune-pid as in the family). The choice between best
# and active was made on the dev seeds before this ran; the other gets its eval score beside its dev score.
# The 90 s and 120 s budgets are reported on the dev seeds only.
#   nice -n 10 ddc_experiment family --family config/family_robust_active.yaml --jobs 2
plants:
  nominal: plant.yaml
  heavy: plants/heavy.yaml
  lossy: plants/lossy.yaml
  slow_drive: plants/slow_drive.yaml
  soft_wire: plants/soft_wire.yaml
  dead_zone: plants/dead_zone.yaml
  body_image: plants/body_image.yaml
  noisy: plants/noisy.yaml
seeds: [1, 2, 3, 4, 5]
table: joint_muscle_table.yaml
controller: controller.yaml
experiment: experiment.yaml
ddc_configs:
  best:                               # config/ddc_best.yaml (issue 7), 60 s
    experiment: experiment.yaml
    controller: controller.yaml
    overlay: ddc_best.yaml
  active:                             # + active acquisition in the last 20 s of the same 60 s
    experiment: experiment.yaml
    controller: controller.yaml
    overlay: robust/active.yaml
