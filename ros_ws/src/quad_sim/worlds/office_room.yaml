# An office-like room for the navigation experiment of the dissertation, §6.2 / Figure 6.5:
# start (0 m, 0 m, 0 rad), goal (1 m, 1 m, pi/2), v = 0.1 m/s. A box sits on the straight line
# from start to goal so that go-to-goal alone would hit it and the supervisor has to switch to
# avoid-obstacle / follow-wall; desks, a cabinet and a bin stand along the walls. Every gap the
# robot (footprint radius 0.19 m) must pass is at least 0.55 m wide.
bounds: [-1.5, -1.5, 3.5, 3.0]
obstacles:
  # cardboard box, 0.3 m x 0.3 m, centred at (0.55, 0.45) on the start-goal diagonal
  - [[0.40, 0.30], [0.70, 0.30], [0.70, 0.60], [0.40, 0.60]]
  # desk along the south wall
  - [[1.60, -1.50], [3.20, -1.50], [3.20, -0.70], [1.60, -0.70]]
  # filing cabinet in the north-west corner
  - [[-1.50, 2.20], [-0.90, 2.20], [-0.90, 3.00], [-1.50, 3.00]]
  # desk along the east wall
  - [[2.70, 0.60], [3.50, 0.60], [3.50, 2.20], [2.70, 2.20]]
  # waste bin (octagon, radius 0.15 m) beside the goal
  - [[1.95, 1.10], [1.89, 1.24], [1.75, 1.30], [1.61, 1.24], [1.55, 1.10], [1.61, 0.96], [1.75, 0.90], [1.89, 0.96]]
  # chair (pentagon) behind the start
  - [[-0.70, -0.45], [-0.45, -0.30], [-0.50, -0.05], [-0.80, -0.05], [-0.90, -0.30]]
