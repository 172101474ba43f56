# The PUMA 560 with joint 1 restricted to +-10 deg: poses to the side are
# reachable by the geometry but by no branch within the limits.
name: narrow_limits
convention: standard_dh
angle_unit: deg
joints:
  - {a: 0.0,    alpha: 90,  d: 0.67183, min: -10,  max: 10,  vel_max: 90, acc_max: 180}
  - {a: 0.4318, alpha: 0,   d: 0.0,     min: -45,  max: 225, vel_max: 90, acc_max: 180}
  - {a: 0.0203, alpha: -90, d: 0.15005, min: -225, max: 45,  vel_max: 90, acc_max: 180}
  - {a: 0.0,    alpha: 90,  d: 0.4318,  min: -110, max: 170, vel_max: 180, acc_max: 360}
  - {a: 0.0,    alpha: -90, d: 0.0,     min: -100, max: 100, vel_max: 180, acc_max: 360}
  - {a: 0.0,    alpha: 0,   d: 0.0,     min: -266, max: 266, vel_max: 180, acc_max: 360}
