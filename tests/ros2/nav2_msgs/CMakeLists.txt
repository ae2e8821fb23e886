# A stand-in for Nav2's nav2_msgs holding only NavigateToPose, so the peer tests can run a fake
# Nav2 server without Nav2 (which is not on PyPI).
cmake_minimum_required(VERSION 3.20)
project(nav2_msgs)
find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(std_msgs REQUIRED)
find_package(action_msgs REQUIRED)
rosidl_generate_interfaces(${PROJECT_NAME}
  "action/NavigateToPose.action"
  DEPENDENCIES builtin_interfaces geometry_msgs std_msgs action_msgs)
ament_export_dependencies(rosidl_default_runtime)
ament_package()
