# A 1 m wide corridor between two 3 m walls, entered from the side of its mouth.
bounds: [-1.0, -2.0, 5.5, 2.0]
obstacles:
  - [[0.80, 0.50], [3.80, 0.50], [3.80, 0.65], [0.80, 0.65]]
  - [[0.80, -0.65], [3.80, -0.65], [3.80, -0.50], [0.80, -0.50]]
start: [0.0, -0.3, 0.5]
goal: [4.6, 0.0, 0.0]
time_limit: 90
