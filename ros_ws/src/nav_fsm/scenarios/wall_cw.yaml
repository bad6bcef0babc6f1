# A long wall across the way, the goal beyond it and to the left: (3.29) picks clockwise
# (wall on the robot's right), round the wall's upper end.
bounds: [-1.0, -2.0, 4.0, 2.0]
obstacles:
  - [[1.40, -1.20], [1.55, -1.20], [1.55, 0.90], [1.40, 0.90]]
start: [0.0, 0.0, 0.0]
goal: [3.0, 0.4, 0.0]
time_limit: 90
