cmake_minimum_required(VERSION 3.8)
project(packing_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)

# The Rust crate in this folder (Cargo.toml, build.rs) is generated from these same files.
file(GLOB msg_files RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} msg/*.msg)
file(GLOB srv_files RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} srv/*.srv)
file(GLOB action_files RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} action/*.action)
# A glob is read at configure time only: reconfigure when a file is added or removed.
set(deps builtin_interfaces std_msgs geometry_msgs)
if(action_files)
  # An action's goal/result/feedback services and its status message come from action_msgs.
  find_package(action_msgs REQUIRED)
  list(APPEND deps action_msgs)
endif()

rosidl_generate_interfaces(${PROJECT_NAME}
  ${msg_files}
  ${srv_files}
  ${action_files}
  DEPENDENCIES ${deps}
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
