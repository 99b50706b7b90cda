<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>msl_agents</name>
  <version>0.1.0</version>
  <description>Metaheuristics (GA, POLY, CK, SA, PSO, hybrid), NSGA-II, the 30 benchmark functions, evolved search networks and the search-agent node.</description>
  <maintainer email="maintainers@msl-robotics.org">MSL maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>msl_interfaces</exec_depend>
  <!-- offline tools only (msl-benchmark, msl-train, validation): the world model, the MDP agent core, the filters -->
  <exec_depend>msl_sim</exec_depend>
  <exec_depend>msl_planner</exec_depend>
  <exec_depend>msl_localization</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <exec_depend>python3-distributed</exec_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
