"""ROS 2 nodes of quad_sim: thin adapters from messages and parameters to the core simulators."""
