"""Record ROS 2 topics to rosbag2-compatible MCAP bags, replay them, and print bag info."""

__version__ = '0.1.0'
