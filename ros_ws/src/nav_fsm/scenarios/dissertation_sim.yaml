# §6.2.1 (Figure 6.5): start (0, 0, 0), goal (1 m, 1 m, π/2), v = 0.1 m/s, heading PID 5 / 0.01 / 0.1.
# Dissertation: final (1.0077, 0.9677, 1.6051) after about 35 s. The obstacle layout of its MATLAB
# simulator (Figure 4.6) is not given; one block sits across the straight line to the goal.
bounds: [-0.8, -0.8, 1.8, 1.8]
obstacles:
  - [[0.40, 0.50], [0.60, 0.30], [0.80, 0.50], [0.60, 0.70]]
start: [0.0, 0.0, 0.0]
goal: [1.0, 1.0, 1.5707963]
time_limit: 90
gains:
  cruise_speed: 0.1
  wall_speed: 0.1
  heading_kp: 5.0
  heading_ki: 0.01
  heading_kd: 0.1
  position_tolerance: 0.05
