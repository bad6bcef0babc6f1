# Convex obstacles of several shapes scattered between start and goal (as Figure 4.6).
bounds: [-0.5, -2.0, 5.5, 2.5]
obstacles:
  - [[0.90, -0.30], [1.30, -0.30], [1.30, 0.20], [0.90, 0.20]]        # box on the line
  - [[2.00, 0.60], [2.50, 0.40], [2.40, 1.00]]                        # triangle
  - [[2.10, -0.90], [2.60, -0.90], [2.80, -0.50], [2.35, -0.20], [1.95, -0.50]]  # pentagon
  - [[3.30, -0.10], [3.60, -0.40], [3.90, -0.10], [3.60, 0.20]]        # diamond
  - [[0.30, 1.00], [0.80, 1.00], [0.80, 1.40], [0.30, 1.40]]           # box off the way
start: [0.0, 0.0, 0.0]
goal: [4.8, 0.5, 1.5707963]
time_limit: 120
