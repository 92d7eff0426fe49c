"""ROS 2 plumbing: the monitor and replay nodes. Only this package imports rclpy."""
