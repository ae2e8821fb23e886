# A stand-in for ROS 2's tf2_msgs holding only TFMessage (the type of /tf and /tf_static), so the
# peer tests can publish transforms from rclpy without tf2 (which is not on PyPI).
cmake_minimum_required(VERSION 3.20)
project(tf2_msgs)
find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(geometry_msgs REQUIRED)
rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/TFMessage.msg"
  DEPENDENCIES geometry_msgs)
ament_export_dependencies(rosidl_default_runtime)
ament_package()
