# A 4 m x 4 m walled arena with one square obstacle, for the emulator's default world and the
# driver <-> emulator tests. World file format: docs/architecture.md §3.5.
bounds: [-2.0, -2.0, 2.0, 2.0]
obstacles:
  - [[1.0, -0.3], [1.4, -0.3], [1.4, 0.3], [1.0, 0.3]]
