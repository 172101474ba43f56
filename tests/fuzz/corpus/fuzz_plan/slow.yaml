# Slow enough for reduced-speed mode (flange <= 250 mm/s): J1 0.3 rad in 4 s.
robot: puma560
waypoints:
  - {q: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0], t: 0.0}
  - {q: [0.3, 0.0, 0.0, 0.0, 0.0, 0.0], t: 4.0}
