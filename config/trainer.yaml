# Parameters of trainer (ROS 2 parameter-file format): ~/train turns a recorded stream CSV (or a
# dataset_recorder session directory) into a DDC-Net model file in model_dir and publishes it on
# the latched trainer/model. Declared with types, ranges and descriptions in components/trainer
# (`ddcctl param describe trainer <name>`). Relative paths are resolved against the working
# directory (the project root when started from bringup/).
trainer:
  ros__parameters:
    model_dir: models           # created if missing; configure fails when it is not writable
    model_file: ""              # a model published at activate (e.g. last run's), "" = none until trained
    horizon: 30                 # control ticks; N = 30 (paper, Sec. III): 6 s at 5 Hz
    hidden: [80, 50, 20]        # units; the paper's hidden layers
    epochs: 100                 # epochs; the paper's budget, used when a request says 0
    seed: 1                     # used when a request says 0; same seed and data → same model bit for bit
    batch_size: 32              # windows; lowest held-out loss in 100 epochs in ddcnet's tests (train.hpp)
    learning_rate: 0.003        # Adam step size; chosen with batch_size (train.hpp)
    test_fraction: 0.2          # newest 1/5 held out (paper, Sec. III)
    progress_every_epochs: 1    # epochs; 100 small messages per training is nothing on the bus
