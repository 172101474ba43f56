name: full
convention: standard_dh
angle_unit: rad
joints:
  - {a: 0.0, alpha: 1.5707963267948966, d: 0.67183, offset: 0, min: -2.79, max: 2.79, vel_max: 1.5, acc_max: 3, radius: 0.10}
  - {a: 0.4318, alpha: 0, d: 0.0, offset: 0, min: -0.78, max: 3.92, vel_max: 1.5, acc_max: 3, radius: 0.08}
  - {a: 0.0203, alpha: -1.5707963267948966, d: 0.15005, offset: 0, min: -3.92, max: 0.78, vel_max: 1.5, acc_max: 3}
  - {a: 0.0, alpha: 1.5707963267948966, d: 0.4318, offset: 0, min: -1.92, max: 2.96, vel_max: 3, acc_max: 6}
  - {a: 0.0, alpha: -1.5707963267948966, d: 0.0, offset: 0, min: -1.74, max: 1.74, vel_max: 3, acc_max: 6}
  - {a: 0.0, alpha: 0, d: 0.0, offset: 0.1, min: -4.64, max: 4.64, vel_max: 3, acc_max: 6, radius: 0.03}
base: {xyz: [0, 0, 0.8], rpy: [0, 0, 0.5]}
tool: {xyz: [0, 0, 0.1], rpy: [0, 0, 0]}
gripper: {palm: [0.08, 0.10, 0.03], finger_length: 0.06, finger_width: 0.02, finger_thickness: 0.012, closed_gap: 0.0, stroke: 0.07}
