robot: puma560
waypoints:
  - {q: [0, 0, 0, 0, 0, 0], t: 0
