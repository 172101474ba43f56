# tars-lab right camera: the robot base frame in this camera's frame
# (OpenCV camera axes: x right, y down, z forward; metres).
# Camera centre in the base frame: [2.3251, -0.8455, 1.2500],
# looking at [0.35, 0.0, 0.55]; stereo baseline 0.12 m.
T_camera_base:
  rows: 4
  cols: 4
  data: [0.419058177, 0.907959385, 0.0, -0.206670362, 0.281366867, -0.129861631, -0.950772656, 0.424446557, -0.863262955, 0.398429056, -0.309889266, 2.731452530, 0.0, 0.0, 0.0, 1.000000000]
