, position: [0.5, 0.0, 0.1]objects:
  - {type: sp{ere, id: 3, radius: 0.05, position: [0.5, 0.0, 0.1]}
