# §6.2.2 (Figure 6.6): the office run, start (0, 0, 0), goal (2 m, 0 m, 0), v = 0.5 m/s.
# Dissertation (experiment): final (2.0197, 0.0266, -0.0096) after about 44 s. A box stands on the
# way, slightly to the left of the straight line; walls of a 4.5 m x 3 m room.
bounds: [-1.0, -1.5, 3.5, 1.5]
obstacles:
  - [[0.85, -0.10], [1.20, -0.10], [1.20, 0.35], [0.85, 0.35]]
start: [0.0, 0.0, 0.0]
goal: [2.0, 0.0, 0.0]
time_limit: 60
gains:
  cruise_speed: 0.5
  wall_speed: 0.3
  heading_kp: 5.0
  heading_ki: 0.01
  heading_kd: 0.1
  position_tolerance: 0.05
