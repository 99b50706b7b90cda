<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>msl_localization</name>
  <version>0.1.0</version>
  <description>Particle filters (standard, double, triple, preprocessed+triple, KLD) and the localization node.</description>
  <maintainer email="maintainers@msl-robotics.org">MSL maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>msl_interfaces</exec_depend>
  <!-- msl-locbench only (an offline tool): it runs the filters on the simulator's world model -->
  <exec_depend>msl_sim</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <exec_depend>python3-filterpy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
