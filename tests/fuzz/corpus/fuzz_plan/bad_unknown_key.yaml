robot: puma560
waypoints:
  - {q: [0, 0, 0, 0, 0, 0], t: 0}
  - {q: [0.1, 0, 0, 0, 0, 0], t: 1, speed: 3}
