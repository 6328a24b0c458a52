# Issue 12 (docs/results/robust_ddc.md): the selection round of the online adaptation on the
# DEVELOPMENT seeds 6-10 over the plants of config/family.yaml (the same plants, table,
# controller and protocol; per-plant re-tuned PID from tune-pid as in the family). The
# configuration chosen here is evaluated once on seeds 1-5 (config/family_robust.yaml).
#   nice -n 10 ddc_experiment family --family config/family_robust_dev.yaml --jobs 2
plants:
  nominal: plant.yaml
  heavy: plants/heavy.yaml
  lossy: plants/lossy.yaml
  slow_drive: plants/slow_drive.yaml
  soft_wire: plants/soft_wire.yaml
  dead_zone: plants/dead_zone.yaml
  body_image: plants/body_image.yaml
  noisy: plants/noisy.yaml
seeds: [6, 7, 8, 9, 10]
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
