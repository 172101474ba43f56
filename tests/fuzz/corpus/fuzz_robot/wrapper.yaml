urdf: fuzz.urdf
base_link: base_link
tip_link: tool0
angle_unit: deg
acc_max: [170, 170, 170, 340, 340, 340]
radius: [0.1, 0.08, 0.06, 0.05, 0.045, 0.035]
tool: {xyz: [0, 0, 0.1]}
