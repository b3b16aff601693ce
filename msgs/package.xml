<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>cpg_rbf_msgs</name>
  <version>0.1.0</version>
  <description>
    Custom interfaces of the CPG-RBF locomotion node suite: the policy a controller runs,
    the controller's state, leg faults, policy swapping, episodes run by the trainer over
    DDS, and the training action. Standard interfaces (sensor_msgs/JointState,
    trajectory_msgs/JointTrajectory, rosgraph_msgs/Clock, std_srvs, diagnostic_msgs) are
    used wherever one fits.
  </description>
  <maintainer email="maintainers@cpg-rbf-locomotion.invalid">CPG-RBF ROS 2 maintainers</maintainer>
  <license>Apache-2.0</license>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>

  <depend>builtin_interfaces</depend>
  <depend>std_msgs</depend>
  <depend>action_msgs</depend>

  <exec_depend>rosidl_default_runtime</exec_depend>

  <test_depend>ament_lint_auto</test_depend>

  <member_of_group>rosidl_interface_packages</member_of_group>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
