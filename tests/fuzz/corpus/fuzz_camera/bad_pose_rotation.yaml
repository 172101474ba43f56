# rotation not orthonormal
T_camera_base:
  rows: 4
  cols: 4
  data: [1, 0, 0, 0.1, 0, 1, 0.05, 0.2, 0, 0, 1, 2, 0, 0, 0, 1]
