# A PUMA 560 mounted on a table and carrying a 0.1 m tool: base and tool
# transforms applied, still PUMA-type (closed-form IK).
name: puma_mounted
convention: standard_dh
angle_unit: deg
joints:
  - {a: 0.0,    alpha: 90,  d: 0.67183, min: -160, max: 160, vel_max: 90, acc_max: 180}
  - {a: 0.4318, alpha: 0,   d: 0.0,     min: -45,  max: 225, vel_max: 90, acc_max: 180}
  - {a: 0.0203, alpha: -90, d: 0.15005, min: -225, max: 45,  vel_max: 90, acc_max: 180}
  - {a: 0.0,    alpha: 90,  d: 0.4318,  min: -110, max: 170, vel_max: 180, acc_max: 360}
  - {a: 0.0,    alpha: -90, d: 0.0,     min: -100, max: 100, vel_max: 180, acc_max: 360}
  - {a: 0.0,    alpha: 0,   d: 0.0,     min: -266, max: 266, vel_max: 180, acc_max: 360}
base: {xyz: [0.5, -0.2, 0.8], rpy: [0, 0, 30]}
tool: {xyz: [0, 0, 0.1], rpy: [0, 0, 0]}
gripper: {palm: [0.06, 0.08, 0.02], finger_length: 0.05, stroke: 0.05}
