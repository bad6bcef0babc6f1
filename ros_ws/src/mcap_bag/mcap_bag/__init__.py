"""Recording ROS 2 topics to rosbag2-compatible MCAP bags, replaying them, and bag info."""
