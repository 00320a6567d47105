"""ROS 2 nodes (the only package that imports rclpy): simulator, hammer, frf, recorder."""
