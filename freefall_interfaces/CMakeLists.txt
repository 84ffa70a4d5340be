cmake_minimum_required(VERSION 3.8)
project(freefall_interfaces)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(std_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/FlightCondition.msg"
  "msg/ReleaseCommand.msg"
  "msg/FaultCommand.msg"
  "msg/ResetCommand.msg"
  "msg/GearState.msg"
  "msg/ActuatorHydraulics.msg"
  "msg/HydraulicState.msg"
  "msg/RigState.msg"
  "msg/LockEvent.msg"
  "msg/ExtensionReport.msg"
  "msg/GearIndication.msg"
  "msg/SimHeartbeat.msg"
  "srv/Step.srv"
  "srv/Record.srv"
  "srv/Hold.srv"
  DEPENDENCIES builtin_interfaces std_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
