"""What the seatvib packages share; rclpy only in seat_common.ros."""
