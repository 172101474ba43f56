objects:
  - {type: sphere, id: 20, radius: 0.05, position: [0.5, 0.0, 0.1]}
  - {type: sphere, id: 21, radius: .nan, position: [0.5, 0.2, 0.1]}
