<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>gbc_segmentation</name>
  <version>0.1.0</version>
  <description>Part segmentation of object meshes at deep concavities (paper section 4.1) and point cloud to mesh reconstruction.</description>
  <maintainer email="gbc-maintainers@example.com">GBC maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>gbc_common</exec_depend>
  <exec_depend>gbc_interfaces</exec_depend>
  <exec_depend>gbc_ros</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-trimesh-pip</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <!-- pip-only, no rosdep key (requirements/python.txt): open3d-cpu -->

  <test_depend>gbc_objects</test_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
