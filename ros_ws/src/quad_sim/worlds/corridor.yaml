# An L-shaped corridor 1.2 m wide: along +x on the centre line y = 0.6 from x = 0.6 to the
# corner at (8.0, 0.6), then along +y on x = 8.0 up to y = 5.5. For follow-wall tests.
bounds: [0.0, 0.0, 8.6, 6.0]
obstacles:
  # the block inside the L
  - [[0.0, 1.2], [7.4, 1.2], [7.4, 6.0], [0.0, 6.0]]
  # a pillar narrowing the corridor to 0.8 m at x = 4
  - [[3.8, 0.0], [4.2, 0.0], [4.2, 0.4], [3.8, 0.4]]
