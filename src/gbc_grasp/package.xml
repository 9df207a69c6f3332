<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>gbc_grasp</name>
  <version>0.1.0</version>
  <description>n-finger force-closure grasp synthesis on the handle with the paper's sufficient condition (section 6).</description>
  <maintainer email="gbc-maintainers@example.com">GBC maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>gbc_common</exec_depend>
  <exec_depend>gbc_hands</exec_depend>
  <exec_depend>gbc_interfaces</exec_depend>
  <exec_depend>gbc_physics</exec_depend>
  <exec_depend>gbc_ros</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-trimesh-pip</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>

  <test_depend>gbc_objects</test_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
