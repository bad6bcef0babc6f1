"""Physics of the quadrotor and the differential-drive ground robot, transport delay, payload, and the simulator
nodes (dissertation eqs. 3.1-3.3, 3.39-3.90, 3.112-3.122)."""
