cmake_minimum_required(VERSION 3.8)
project(msl_interfaces)

find_package(ament_cmake REQUIRED)
find_package(ament_cmake_python REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/GradientReading.msg"
  "msg/BeaconRanges.msg"
  "msg/SourceReport.msg"
  "msg/MissionStatus.msg"
  DEPENDENCIES std_msgs geometry_msgs
)

# The robot-side runtime (topic contract, QoS, frames, parameters, node runner,
# message conversions, GridMap, errors): a pure-Python package installed beside
# the generated message modules, so robot-side packages need only msl_interfaces.
ament_python_install_package(msl_runtime)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
