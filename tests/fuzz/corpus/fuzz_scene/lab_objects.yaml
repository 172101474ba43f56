# Objects on the tars-lab bench (firmware_shims/lab cameras), robot base
# frame, metres: a target sphere in front of the arm, a crate on the floor
# and an upright post. test_integration projects the sphere's centre.
objects:
  - {type: sphere, id: 20, radius: 0.07, position: [0.55, -0.45, 0.35]}
  - {type: box, id: 21, size: [0.3, 0.2, 0.2], position: [0.7, 0.45, 0.1]}
  - {type: cylinder, id: 22, radius: 0.03, p0: [0.2, -0.7, 0.0], p1: [0.2, -0.7, 0.6]}
