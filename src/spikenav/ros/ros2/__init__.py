"""spikenav on ROS 2 over DDS (Cyclone DDS), without rclpy: messages, topics, tf, the node and the simulated park."""
