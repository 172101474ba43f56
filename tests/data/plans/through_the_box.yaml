# From the lab's start pose (tars-puma-emu's qn) the arm swings 10 degrees
# to -y and lowers its tool down onto the table where the box stands
# (firmware_shims/lab/lab_objects.yaml), then back up: test_point_cli and
# test_depth's stereo obstacle checks. With the box there it passes through
# it; without the box it clears the table, the post and itself.
robot: puma560
waypoints:
  - {q: [0.0, 0.7853981633974483, -3.141592653589793, 0.0, 0.7853981633974483, 0.0], t: 0.0, gripper: 0.5}
  - {q: [-0.17453292519943295, 0.0, -1.7453292519943295, 0.0, 0.7853981633974483, 0.0], t: 3.0}
  - {q: [-0.17453292519943295, 0.7853981633974483, -3.141592653589793, 0.0, 0.7853981633974483, 0.0], t: 6.0}
