"""What every node of the workspace shares: runtime, parameters, QoS, frames and robot data.

The lowest package (docs/architecture.md §2): it depends on rclpy and the standard message
packages only, and every other package may depend on it. Its ROS-free modules (``angles``,
``robot_config``, ``robot_description``) import no rclpy.
"""
