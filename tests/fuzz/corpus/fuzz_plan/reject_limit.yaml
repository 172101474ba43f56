# J3 beyond its +45 deg limit at waypoint 1 (0.9 rad = 51.6 deg).
robot: puma560
waypoints:
  - {q: [0, 0, 0, 0, 0, 0], t: 0}
  - {q: [0, 0, 0.9, 0, 0, 0], t: 3}
