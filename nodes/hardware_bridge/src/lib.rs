//! The hardware_bridge node: MORF's Dynamixel servos behind the robot_bridge interface
