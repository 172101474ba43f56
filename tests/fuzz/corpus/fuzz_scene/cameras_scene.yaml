# A sphere and two boxes around the PUMA, robot base frame, metres.
objects:
  - {type: sphere, id: 20, radius: 0.06, position: [0.55, 0.35, 0.1]}
  - type: box
    id: 21
    size: [0.25, 0.2, 0.15]
    T_base_object:
      rows: 4
      cols: 4
      data: [0.866025403784, -0.5, 0, 0.6, 0.5, 0.866025403784, 0, -0.35, 0, 0, 1, 0.075, 0, 0, 0, 1]
  - {type: box, id: 22, size: [0.1, 0.1, 0.1], position: [0.8, 0.0, 0.05]}
