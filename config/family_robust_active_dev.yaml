# Issue 12 item 3 (docs/results/robust_ddc.md): the selection round of active acquisition on the
# DEVELOPMENT seeds 6-10 over the plants of config/family.yaml (the same plants, table,
# controller and protocol; per-plant re-tuned PID from tune-pid as in the family), and what the
# data budgets of 90 s and 120 s give with and without it. Only the 60 s choice (best or active)
# is evaluated once on seeds 1-5 (config/family_robust_active.yaml).
#   nice -n 10 ddc_experiment family --family config/family_robust_active_dev.yaml --jobs 2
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
  best:                               # config/ddc_best.yaml (issue 7), 60 s
    experiment: experiment.yaml
    controller: controller.yaml
    overlay: ddc_best.yaml
  active:                             # + active acquisition in the last 20 s of the same 60 s
    experiment: experiment.yaml
    controller: controller.yaml
    overlay: robust/active.yaml
  best_90s:
    experiment: experiment.yaml
    controller: controller.yaml
    overlay: [ddc_best.yaml, robust/budget_90.yaml]
  active_90s:                         # the last 30 s of 90 s active
    experiment: experiment.yaml
    controller: controller.yaml
    overlay: [robust/active.yaml, robust/budget_90.yaml]
  best_120s:
    experiment: experiment.yaml
    controller: controller.yaml
    overlay: [ddc_best.yaml, robust/budget_120.yaml]
  active_120s:                        # the last 40 s of 120 s active
    experiment: experiment.yaml
    controller: controller.yaml
    overlay: [robust/active.yaml, robust/budget_120.yaml]
