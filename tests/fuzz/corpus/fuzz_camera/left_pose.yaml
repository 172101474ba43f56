# Robot base in the left camera frame (OpenCV: x right, y down, z forward).
# Camera at (2.6, -0.7, 1.2) m in the base frame, looking at (0.1, 0, 0.65).
T_camera_base:
  rows: 4
  cols: 4
  data: [0.26962992552, 0.962964019714, -0, -0.026962992552, 0.199576463234, -0.0558814097055, -0.978287536143, 0.615929252169, -0.94205569824, 0.263775595507, -0.207252253613, 2.88269043662, 0, 0, 0, 1]
