"""The live_view nodes (thin rclpy wrappers around live_view.core)."""
