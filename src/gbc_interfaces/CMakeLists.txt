cmake_minimum_required(VERSION 3.8)
project(gbc_interfaces)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(sensor_msgs REQUIRED)
find_package(trajectory_msgs REQUIRED)
find_package(shape_msgs REQUIRED)
find_package(action_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/StageTiming.msg"
  "msg/Status.msg"
  "msg/ObjectMesh.msg"
  "msg/Superquadric.msg"
  "msg/Part.msg"
  "msg/SegmentedObject.msg"
  "msg/Contact.msg"
  "msg/GripperTranslation.msg"
  "msg/Grasp.msg"
  "msg/GraspList.msg"
  "msg/StageProgress.msg"
  "msg/ViewSummary.msg"
  "srv/PlanGrasp.srv"
  "srv/PlanViewGrasps.srv"
  "action/PlanGrasp.action"
  "action/PlanViewGrasps.action"
  DEPENDENCIES std_msgs geometry_msgs sensor_msgs trajectory_msgs shape_msgs action_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
