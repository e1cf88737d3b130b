<?xml version="1.0"?>
<package format="3">
  <name>borfeo</name>
  <version>0.1.0</version>
  <description>
    Bayesian optimization of a face robot's expressions (BORFEO): a camera films
    the face, an emotion recognizer scores it, and a Gaussian-process optimizer
    (GP-UCB) proposes the next actuator vector until the target emotion scores
    high. Ships a safety gate to the robot, a simulated face, an offline scorer,
    the optimizer with a durable trial log, and analysis tools.
  </description>
  <maintainer email="borfeo-dev@example.org">borfeo developers</maintainer>
  <license>MIT</license>

  <buildtool_depend>catkin</buildtool_depend>

  <build_depend>message_generation</build_depend>
  <build_export_depend>message_runtime</build_export_depend>
  <exec_depend>message_runtime</exec_depend>

  <depend>std_msgs</depend>
  <depend>sensor_msgs</depend>
  <depend>actionlib_msgs</depend>

  <exec_depend>rospy</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>diagnostic_updater</exec_depend>
  <exec_depend>actionlib</exec_depend>
  <exec_depend>cv_bridge</exec_depend>
  <exec_depend>camera_calibration_parsers</exec_depend>
  <exec_depend>rosbag</exec_depend>
  <exec_depend>topic_tools</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-numpy</exec_depend>

  <test_depend>rostest</test_depend>
  <test_depend>roslaunch</test_depend>
  <test_depend>rosunit</test_depend>
  <test_depend>python3-pytest</test_depend>
</package>
