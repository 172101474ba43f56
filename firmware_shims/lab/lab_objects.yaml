# The real objects of the filmed lab besides the arm (tars-lab --video scene
# films them; docs/lab_scene.md), robot base frame, metres. Placed between
# the cameras and the demo's workspace so that the phantom passes behind
# them: when the demo lowers its tool in front of the arm it goes behind
# the box on the table, and when it swings to +y it goes behind the post.
# The arm at its start pose (qn) stays in clear view. They are not in the
# client's scene: to the client they are unknown obstacles, seen by stereo
# (docs/stereo.md). Paint by id modulo 4 (0 red, 1 yellow, 2 teal, 3 magenta).
objects:
  # the table: a top at 0.35 m and four legs (teal)
  - {type: box, id: 30, size: [0.40, 0.60, 0.04], position: [0.85, -0.25, 0.33]}
  - {type: cylinder, id: 34, radius: 0.02, p0: [0.67, -0.53, 0.0], p1: [0.67, -0.53, 0.31]}
  - {type: cylinder, id: 38, radius: 0.02, p0: [1.03, -0.53, 0.0], p1: [1.03, -0.53, 0.31]}
  - {type: cylinder, id: 42, radius: 0.02, p0: [0.67, 0.03, 0.0], p1: [0.67, 0.03, 0.31]}
  - {type: cylinder, id: 46, radius: 0.02, p0: [1.03, 0.03, 0.0], p1: [1.03, 0.03, 0.31]}
  # a box on the table (yellow)
  - {type: box, id: 33, size: [0.16, 0.20, 0.22], position: [0.86, -0.28, 0.46]}
  # an upright post beside the table (magenta)
  - {type: cylinder, id: 35, radius: 0.035, p0: [1.15, -0.24, 0.0], p1: [1.15, -0.24, 1.3]}
