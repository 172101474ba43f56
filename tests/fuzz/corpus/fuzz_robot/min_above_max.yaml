name: bad
convention: standard_dh
angle_unit: deg
joints:
  - {a: 0.0, alpha: 90, d: 0.5, min: -90, max: 90, vel_max: 90, acc_max: 180}
  - {a: 0.0, alpha: 90, d: 0.5, min: -90, max: 90, vel_max: 90, acc_max: 180}
  - {a: 0.0, alpha: 90, d: 0.5, min: -90, max: 90, vel_max: 90, acc_max: 180}
  - {a: 0.0, alpha: 90, d: 0.5, min: 90, max: -90, vel_max: 90, acc_max: 180}
  - {a: 0.0, alpha: 90, d: 0.5, min: -90, max: 90, vel_max: 90, acc_max: 180}
  - {a: 0.0, alpha: 90, d: 0.5, min: -90, max: 90, vel_max: 90, acc_max: 180}
