<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>origami_ros</name>
  <version>0.1.0</version>
  <description>Origami crease patterns as MuJoCo flex mechanisms: simulate, drive over ROS 2 topics, optimize
    designs with CMA-ES, and run the same commands on two Dynamixel motors.</description>
  <maintainer email="origami-ros@users.noreply.github.com">origami_ros developers</maintainer>
  <license>Apache-2.0</license>

  <buildtool_depend>ament_python</buildtool_depend>

  <!-- Keys are rosdep's (rosdistro's rosdep/base.yaml, python.yaml) or released Jazzy packages;
       test/test_packaging.py checks them against what origami_ros/ and launch/ import. -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>lifecycle_msgs</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-imageio</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <!-- rosdep installs these three with pip (their keys are pip keys on Debian and Ubuntu) -->
  <exec_depend>python3-mujoco-pip</exec_depend>
  <exec_depend>python3-triangle-pip</exec_depend>
  <exec_depend>python3-gymnasium-pip</exec_depend>
  <!-- The Python module comes with Jazzy's released dynamixel_sdk package (4.0.x); its port handler
       imports pyserial without declaring it, so python3-serial is listed here. -->
  <exec_depend>dynamixel_sdk</exec_depend>
  <exec_depend>python3-serial</exec_depend>
  <!-- cma (CMA-ES, origami_ros/optimize) has no rosdep key: install it with pip at the version in
       requirements.txt (see README, "With a full ROS install"). -->

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-pytest-timeout</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <test_depend>python3-setuptools</test_depend>
  <!-- playwright (the editor's browser tests, skipped without it) has no rosdep key: pip. -->

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
