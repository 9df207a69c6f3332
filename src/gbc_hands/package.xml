<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>gbc_hands</name>
  <version>0.1.0</version>
  <description>Robot hand models (URDF + meshes + grasp YAML) and hand kinematics/collision for GBC</description>
  <maintainer email="gbc-maintainers@example.com">GBC maintainers</maintainer>
  <license>Apache-2.0</license>
  <!-- The vendored hand descriptions keep their own licences (each folder's PROVENANCE.md). -->
  <license file="gbc_hands/descriptions/franka_hand/LICENSE.txt">Apache-2.0</license>
  <license file="gbc_hands/descriptions/robotiq_2f85/LICENSE">BSD-2-Clause</license>
  <license file="gbc_hands/descriptions/barrett_bh282/LICENSE">BSD-3-Clause</license>
  <license file="gbc_hands/descriptions/allegro_right/LICENSE">BSD</license>

  <exec_depend>gbc_common</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-trimesh-pip</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <!-- pip-only, no rosdep key (requirements/python.txt): mujoco, open3d-cpu, python-fcl -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
