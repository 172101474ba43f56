# J1 2 rad in 1 s: peak velocity 3 rad/s > 1.5 rad/s.
robot: puma560
waypoints:
  - {q: [-1, 0, 0, 0, 0, 0], t: 0}
  - {q: [1, 0, 0, 0, 0, 0], t: 1}
