# The part of ros-controls' control_msgs (branch jazzy, 5.8.0) that the cell's arm speaks: the
# FollowJointTrajectory and GripperCommand actions and the messages they use, with the same
# files, so their type hashes are those of the real package. COLCON_IGNORE keeps colcon from
# building it in a workspace; tests/setup_ros.sh builds it for the test venv only when the venv
# has no control_msgs of its own (see ../README.md).
cmake_minimum_required(VERSION 3.10)

project(control_msgs)

find_package(action_msgs REQUIRED)
find_package(ament_cmake REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
find_package(trajectory_msgs REQUIRED)

# The Rust types (../build.rs) are generated from these same files.
set(msg_files
  msg/GripperCommand.msg
  msg/JointComponentTolerance.msg
  msg/JointTolerance.msg
)

set(action_files
  action/FollowJointTrajectory.action
  action/GripperCommand.action
)

rosidl_generate_interfaces(${PROJECT_NAME}
  ${action_files}
  ${msg_files}
  DEPENDENCIES
    action_msgs
    builtin_interfaces
    geometry_msgs
    std_msgs
    trajectory_msgs
)
ament_export_dependencies(rosidl_default_runtime)
ament_package()
