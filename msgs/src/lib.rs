//! ROS 2 interface types (filled in by the node-suite work).
