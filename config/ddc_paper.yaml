# The paper's DDC configuration (DESIGN §5), restated so that a launch file can pick the
# controller's overlay by name (ddc_config:=paper | best): config/controller.yaml already holds
# these values; this overlay changes nothing. config/ddc_best.yaml is the other choice.
controller:
  ros__parameters:
    ddc:
      alpha: 30.0              # the paper's smoothness weight
      offset_correction: false # no model-bias correction (beyond the paper)
