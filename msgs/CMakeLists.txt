cmake_minimum_required(VERSION 3.8)
project(lander_msgs)

find_package(ament_cmake REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(sensor_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/LanderState.msg"
  "msg/LanderStates.msg"
  "msg/LearnerStats.msg"
  "msg/SimStatus.msg"
  "msg/ThrustCommand.msg"
  "msg/ThrustCommands.msg"
  "srv/Claim.srv"
  "srv/Label.srv"
  "srv/Render.srv"
  "srv/Reset.srv"
  DEPENDENCIES builtin_interfaces sensor_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
