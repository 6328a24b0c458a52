# Issue 12 item 3: a data budget of 90 s instead of 60 s (the same exploration rule, longer), applied
# after another overlay (a family file's `overlay: [config, this]`), to show what more robot time gives.
ddc_experiment:
  ros__parameters:
    exploration:
      duration_s: 90.0
