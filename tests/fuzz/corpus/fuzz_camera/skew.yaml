image_width: 640
image_height: 480
camera_name: skew
camera_matrix:
  rows: 3
  cols: 3
  data: [525.0, 3.0, 322.4, 0, 521.0, 236.8, 0, 0, 1]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [-0.25, 0.07, -0.0006, 0.0009, -0.008]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]
projection_matrix:
  rows: 3
  cols: 4
  data: [525.0, 3.0, 322.4, 0, 0, 521.0, 236.8, 0, 0, 0, 1, 0]
