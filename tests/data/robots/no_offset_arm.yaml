# A PUMA-type arm without shoulder offset (d2 + d3 = 0), joint offsets set
# and d6 > 0: its wrist centre can lie on the shoulder axis (singular theta1).
name: no_offset_arm
convention: standard_dh
angle_unit: rad
joints:
  - {a: 0.0, alpha: 1.5707963267948966,  d: 0.4, offset: 0.0, min: -3.0, max: 3.0, vel_max: 2, acc_max: 4}
  - {a: 0.5, alpha: 0.0,                 d: 0.0, offset: 1.5707963267948966, min: -3.0, max: 3.0, vel_max: 2, acc_max: 4}
  - {a: 0.0, alpha: 1.5707963267948966,  d: 0.0, offset: 0.0, min: -3.0, max: 3.0, vel_max: 2, acc_max: 4}
  - {a: 0.0, alpha: -1.5707963267948966, d: 0.45, min: -3.0, max: 3.0, vel_max: 3, acc_max: 6}
  - {a: 0.0, alpha: 1.5707963267948966,  d: 0.0, min: -2.0, max: 2.0, vel_max: 3, acc_max: 6}
  - {a: 0.0, alpha: 0.0,                 d: 0.1, min: -3.0, max: 3.0, vel_max: 3, acc_max: 6}
