<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>gbc_tools</name>
  <version>0.1.0</version>
  <description>Composition root of GBC: the offline pipeline, the full-grasp service, the node table and suite launcher, the gbc command line, bags, pictures and training-data tools.</description>
  <maintainer email="gbc-maintainers@example.com">GBC maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>gbc_common</exec_depend>
  <exec_depend>gbc_grasp</exec_depend>
  <exec_depend>gbc_handle</exec_depend>
  <exec_depend>gbc_hands</exec_depend>
  <exec_depend>gbc_interfaces</exec_depend>
  <exec_depend>gbc_objects</exec_depend>
  <exec_depend>gbc_physics</exec_depend>
  <exec_depend>gbc_ros</exec_depend>
  <exec_depend>gbc_segmentation</exec_depend>
  <exec_depend>gbc_superquadric</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-pil</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>shape_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <!-- pip-only, no rosdep key (requirements/python.txt): open3d-cpu (preloaded by a batch task), pyarrow, ray, rosbags -->

  <test_depend>geometry_msgs</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-scipy</test_depend>
  <test_depend>python3-trimesh-pip</test_depend>
  <test_depend>trajectory_msgs</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
