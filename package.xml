<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>potgame</name>
  <version>0.1.0</version>
  <description>
    Interactive, constrained multi-agent trajectory planning for Crazyflie
    swarms as a constrained dynamic potential game (potgame_planner), and a
    PyBullet simulator of two Crazyflies carrying a rod past walking humans
    (potgame_sim).
  </description>
  <!-- catkin_pkg validates this address; an invalid one makes colcon
       silently treat the package as plain Python instead of ament_python. -->
  <maintainer email="maintainers@users.noreply.potgame.example">potgame maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
