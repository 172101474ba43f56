# The PUMA 560 URDF with what URDF cannot say: the chain's ends (the camera
# branch of bad/branching.urdf is skipped by naming the tip), acceleration
# limits, a mounting transform, a tool and a gripper.
urdf: puma560_camera.urdf
base_link: base_link
tip_link: flange
name: puma_on_table
angle_unit: deg
acc_max: [170, 170, 170, 340, 340, 340]
radius: [0.11, 0.08, 0.06, 0.05, 0.045, 0.035]
base: {xyz: [0.5, -0.2, 0.8], rpy: [0, 0, 30]}
tool: {xyz: [0, 0, 0.1]}
gripper: {palm: [0.06, 0.08, 0.02], stroke: 0.05}
