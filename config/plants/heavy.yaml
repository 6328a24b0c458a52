# Variant plant: twice the rotating inertia (heavier rollers / a passenger's worth of wheel
# load on the roller), everything else as plant.yaml. Tests whether gains tuned on the nominal
# plant hold on another one (DESIGN §6 "a family of variants").
base: ../plant.yaml
set:
  coms.inertia: 1.8          # kg m^2; 2x nominal 0.9 -> speed time constant 60 s, half the acceleration per N m
