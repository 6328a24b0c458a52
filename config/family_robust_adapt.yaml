# Issue 12 (docs/results/robust_ddc.md): the ONE evaluation (seeds 1-5) of the options scored on
# development seeds 6-10 in config/family_robust_dev.yaml (the same plants, table,
# controller and protocol; per-plant re-tuned PID from tune-pid as in the family). The
# choice was made on the dev seeds before this ran; this file gives each option its eval score.
#   nice -n 10 ddc_experiment family --family config/family_robust_adapt.yaml --jobs 2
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
  best:                               # config/ddc_best.yaml (issue 7)
    experiment: experiment.yaml
    controller: controller.yaml
    overlay: ddc_best.yaml
  adapt:                              # + fast online adaptation (issue 12 item 4)
    experiment: experiment.yaml
    controller: controller.yaml
    overlay: robust/adapt.yaml
  adapt_no_offset:                    # + adaptation, without the offset estimator
    experiment: experiment.yaml
    controller: controller.yaml
    overlay: robust/adapt_no_offset.yaml
