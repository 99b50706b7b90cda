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

# Introspection without the ros2 CLI (no wheel): msl-topic, msl-node (msl_runtime.tools).
# On PATH from install/msl_interfaces/bin, like every package's console scripts.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
foreach(tool_module "msl-topic;topic" "msl-node;node")
  list(GET tool_module 0 TOOL)
  list(GET tool_module 1 MODULE)
  configure_file(scripts/msl-tool.in ${CMAKE_CURRENT_BINARY_DIR}/${TOOL} @ONLY)
  install(PROGRAMS ${CMAKE_CURRENT_BINARY_DIR}/${TOOL} DESTINATION bin)
endforeach()

ament_export_dependencies(rosidl_default_runtime)
ament_package()
