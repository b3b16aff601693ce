//! The sim_bridge node: the rapier simulation of a robot folder behind the robot_bridge interface
