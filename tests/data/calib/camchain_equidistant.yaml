# A Kalibr stereo camchain (kalibr_calibrate_cameras output layout), values
# in the range of a 640x480 pair with a 12 cm baseline.
cam0:
  cam_overlaps: [1]
  camera_model: pinhole
  distortion_coeffs: [-0.2831, 0.0739, 0.00019, 1.76e-05]
  distortion_model: equidistant
  intrinsics: [458.654, 457.296, 367.215, 248.375]
  resolution: [752, 480]
  rostopic: /cam0/image_raw
cam1:
  T_cn_cnm1:
  - [0.9999972564, 0.0022799, -0.0003, -0.1101]
  - [-0.0022806, 0.9999963, -0.0014, 0.0004]
  - [0.00029680, 0.0014007, 0.999999, -0.0008]
  - [0.0, 0.0, 0.0, 1.0]
  cam_overlaps: [0]
  camera_model: pinhole
  distortion_coeffs: [-0.2837, 0.0745, -0.0001, -3.5e-05]
  distortion_model: equidistant
  intrinsics: [457.587, 456.134, 379.999, 255.238]
  resolution: [752, 480]
  rostopic: /cam1/image_raw
