# An empty 10 m x 10 m arena: four walls, nothing else. The robot can start anywhere
# with |x|, |y| < 4.8 (footprint radius 0.19 m).
bounds: [-5.0, -5.0, 5.0, 5.0]
obstacles: []
