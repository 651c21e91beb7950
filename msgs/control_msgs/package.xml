<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>control_msgs</name>
  <version>5.8.0</version>
  <description>
    The FollowJointTrajectory and GripperCommand actions of ros-controls' control_msgs (branch
    jazzy, 5.8.0) and the messages they use, from the same files: for the packing cell's tests
    where the real control_msgs is not installed. Never built by colcon (COLCON_IGNORE): an
    installed control_msgs is the one to use.
  </description>
  <maintainer email="packing-cell@example.com">packing cell developers</maintainer>

  <license>BSD-3-Clause</license>

  <url type="website">https://control.ros.org</url>
  <author email="sglaser@willowgarage.com">Stuart Glaser</author>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>

  <depend>action_msgs</depend>
  <depend>builtin_interfaces</depend>
  <depend>geometry_msgs</depend>
  <depend>std_msgs</depend>
  <depend>trajectory_msgs</depend>

  <exec_depend>rosidl_default_runtime</exec_depend>

  <member_of_group>rosidl_interface_packages</member_of_group>
  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
