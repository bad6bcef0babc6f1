# The mirror image of wall_cw: the goal to the right, (3.28) picks counter-clockwise
# (wall on the robot's left), round the wall's lower end.
bounds: [-1.0, -2.0, 4.0, 2.0]
obstacles:
  - [[1.40, -0.90], [1.55, -0.90], [1.55, 1.20], [1.40, 1.20]]
start: [0.0, 0.0, 0.0]
goal: [3.0, -0.4, 0.0]
time_limit: 90
