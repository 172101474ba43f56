# tars-lab right camera intrinsics (ROS camera_info). These are the ground
# truth of the emulated cameras; a real lab writes its own from a calibration.
image_width: 640
image_height: 480
camera_name: tars_lab_right
camera_matrix:
  rows: 3
  cols: 3
  data: [620.0, 0.0, 321.5, 0.0, 620.0, 240.3, 0.0, 0.0, 1.0]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [-0.11, 0.045, -0.0006, 0.0004, 0.0]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
projection_matrix:
  rows: 3
  cols: 4
  data: [620.0, 0.0, 321.5, 0.0, 0.0, 620.0, 240.3, 0.0, 0.0, 0.0, 1.0, 0.0]
