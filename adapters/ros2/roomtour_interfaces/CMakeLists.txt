# roomtour's ROS 2 interfaces: build it in a colcon workspace (`colcon build --packages-select
# roomtour_interfaces`) to implement the robot side in rclcpp/rclpy; tests/ros2/setup_venv.sh
# generates it for the rclpy test peers. The Rust side speaks the same wire layout with
# hand-written types (adapters/src/ros2/messages.rs).
cmake_minimum_required(VERSION 3.20)
project(roomtour_interfaces)
find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(std_msgs REQUIRED)
find_package(action_msgs REQUIRED)
rosidl_generate_interfaces(${PROJECT_NAME}
  "action/ChangeTool.action"
  "action/Clean.action"
  "action/RunMission.action"
  "srv/CheckPoints.srv"
  DEPENDENCIES builtin_interfaces geometry_msgs std_msgs action_msgs)
ament_export_dependencies(rosidl_default_runtime)
ament_package()
