objects:
  - {type: sphere, id: 3, radius: 0.05, position: [0.5, 0.0, 0.1]}
