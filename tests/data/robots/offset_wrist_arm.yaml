# A 6R arm whose wrist is not spherical (a5, d5 != 0): no closed form, the
# numeric inverse must handle it.
name: offset_wrist_arm
convention: standard_dh
angle_unit: deg
joints:
  - {a: 0.05, alpha: 90,  d: 0.5,  min: -170, max: 170, vel_max: 90, acc_max: 180}
  - {a: 0.45, alpha: 0,   d: 0.0,  min: -90,  max: 150, vel_max: 90, acc_max: 180}
  - {a: 0.05, alpha: 90,  d: 0.0,  min: -170, max: 170, vel_max: 90, acc_max: 180}
  - {a: 0.0,  alpha: -90, d: 0.4,  min: -180, max: 180, vel_max: 180, acc_max: 360}
  - {a: 0.03, alpha: 90,  d: 0.04, min: -120, max: 120, vel_max: 180, acc_max: 360}
  - {a: 0.0,  alpha: 0,   d: 0.08, min: -360, max: 360, vel_max: 180, acc_max: 360}
