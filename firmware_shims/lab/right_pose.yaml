# tars-lab right camera: the robot base frame in this camera's frame
# (OpenCV camera axes: x right, y down, z forward; metres).
# Camera centre in the base frame: [2.0249, -0.7454, 1.1500],
# looking at [0.25, 0.0, 0.72]; stereo baseline 0.12 m.
T_camera_base:
  rows: 4
  cols: 4
  data: [0.415759760, 0.909474476, 0.0, -0.163939940, 0.198348699, -0.090673691, -0.975928315, 0.653081212, -0.887581892, 0.405751722, -0.218091551, 2.350570446, 0.0, 0.0, 0.0, 1.000000000]
