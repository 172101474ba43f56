# The standard-DH PUMA 560 of DESIGN.md, written as a robot file. Must load
# to exactly RobotModel::puma560() (test_kin checks it).
name: puma560
convention: standard_dh
angle_unit: deg
joints:
  - {a: 0.0,    alpha: 90,  d: 0.67183, min: -160, max: 160, vel_max: 85.94366926962348, acc_max: 171.88733853924697, radius: 0.10}
  - {a: 0.4318, alpha: 0,   d: 0.0,     min: -45,  max: 225, vel_max: 85.94366926962348, acc_max: 171.88733853924697, radius: 0.075}
  - {a: 0.0203, alpha: -90, d: 0.15005, min: -225, max: 45,  vel_max: 85.94366926962348, acc_max: 171.88733853924697, radius: 0.06}
  - {a: 0.0,    alpha: 90,  d: 0.4318,  min: -110, max: 170, vel_max: 171.88733853924697, acc_max: 343.77467707849394, radius: 0.05}
  - {a: 0.0,    alpha: -90, d: 0.0,     min: -100, max: 100, vel_max: 171.88733853924697, acc_max: 343.77467707849394, radius: 0.045}
  - {a: 0.0,    alpha: 0,   d: 0.0,     min: -266, max: 266, vel_max: 171.88733853924697, acc_max: 343.77467707849394, radius: 0.035}
