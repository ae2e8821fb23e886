# A stand-in for ROS 2's map_msgs holding only OccupancyGridUpdate (the type of Nav2's
# `*/costmap_updates`), so the peer tests can publish costmap updates from rclpy (map_msgs is
# not on PyPI).
cmake_minimum_required(VERSION 3.20)
project(map_msgs)
find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/OccupancyGridUpdate.msg"
  DEPENDENCIES std_msgs)
ament_export_dependencies(rosidl_default_runtime)
ament_package()
