<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>gbc_physics</name>
  <version>0.1.0</version>
  <description>Does the grasp hold? A hand grasp simulated in MuJoCo (close, squeeze, lift and shake, six gravity directions) and the ranked list re-ranked by it</description>
  <maintainer email="gbc-maintainers@example.com">GBC maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>gbc_common</exec_depend>
  <exec_depend>gbc_hands</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-trimesh-pip</exec_depend>
  <!-- pip-only, no rosdep key (requirements/python.txt): coacd, mujoco, open3d-cpu -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
