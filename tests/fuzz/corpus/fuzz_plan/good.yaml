# A valid plan: J1 swings 1.2 rad and back while the elbow lifts; 3 s.
robot: puma560
plan_id: 7
waypoints:
  - {q: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0], t: 0.0, gripper: 1.0}
  - {q: [0.6, 0.2, -0.3, 0.0, 0.4, 0.0], t: 1.5}
  - {q: [1.2, 0.0, 0.0, 0.0, 0.0, 0.5], t: 3.0, gripper: 0.0}
