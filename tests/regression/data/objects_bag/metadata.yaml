rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data: null
  duration:
    nanoseconds: 13014000000
  files:
  - duration:
      nanoseconds: 13014000000
    message_count: 84
    path: objects_bag.mcap
    starting_time:
      nanoseconds_since_epoch: 1000000000
  message_count: 84
  relative_file_paths:
  - objects_bag.mcap
  ros_distro: rosbags
  starting_time:
    nanoseconds_since_epoch: 1000000000
  storage_identifier: mcap
  topics_with_message_count:
  - message_count: 12
    topic_metadata:
      name: /gbc/mesh
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 100
        durability: volatile
        history: keep_last
        lifespan:
          nsec: 0
          sec: 0
        liveliness: system_default
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: reliable
      serialization_format: cdr
      type: gbc_interfaces/msg/ObjectMesh
      type_description_hash: 
        RIHS01_ab5531bd72da2e5c2f6d41e03bf80b9b4de75b4b67c02f026db2e40cb501a38a
  - message_count: 2
    topic_metadata:
      name: /gbc/cloud
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 100
        durability: volatile
        history: keep_last
        lifespan:
          nsec: 0
          sec: 0
        liveliness: system_default
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: reliable
      serialization_format: cdr
      type: sensor_msgs/msg/PointCloud2
      type_description_hash: 
        RIHS01_9198cabf7da3796ae6fe19c4cb3bdd3525492988c70522628af5daa124bae2b5
  - message_count: 14
    topic_metadata:
      name: /gbc/fitted
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 100
        durability: volatile
        history: keep_last
        lifespan:
          nsec: 0
          sec: 0
        liveliness: system_default
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: reliable
      serialization_format: cdr
      type: gbc_interfaces/msg/SegmentedObject
      type_description_hash: 
        RIHS01_2b1159334052c5de614bd25aafbf864001f6f602ceea63a9a97a626bc1ed3c41
  - message_count: 14
    topic_metadata:
      name: /gbc/grasp
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 100
        durability: volatile
        history: keep_last
        lifespan:
          nsec: 0
          sec: 0
        liveliness: system_default
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: reliable
      serialization_format: cdr
      type: gbc_interfaces/msg/Grasp
      type_description_hash: 
        RIHS01_8e2f87243c4342ce18a827c283d4d48092d48571384ca5344758fa9c8406e24e
  - message_count: 14
    topic_metadata:
      name: /gbc/grasps
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 100
        durability: volatile
        history: keep_last
        lifespan:
          nsec: 0
          sec: 0
        liveliness: system_default
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: reliable
      serialization_format: cdr
      type: gbc_interfaces/msg/GraspList
      type_description_hash: 
        RIHS01_0cca2763061fd2eed546053880cc0bc36104f66e19d73dce85515802d7d4c4af
  - message_count: 14
    topic_metadata:
      name: /gbc/handled
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 100
        durability: volatile
        history: keep_last
        lifespan:
          nsec: 0
          sec: 0
        liveliness: system_default
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: reliable
      serialization_format: cdr
      type: gbc_interfaces/msg/SegmentedObject
      type_description_hash: 
        RIHS01_2b1159334052c5de614bd25aafbf864001f6f602ceea63a9a97a626bc1ed3c41
  - message_count: 14
    topic_metadata:
      name: /gbc/segmented
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 100
        durability: volatile
        history: keep_last
        lifespan:
          nsec: 0
          sec: 0
        liveliness: system_default
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: reliable
      serialization_format: cdr
      type: gbc_interfaces/msg/SegmentedObject
      type_description_hash: 
        RIHS01_2b1159334052c5de614bd25aafbf864001f6f602ceea63a9a97a626bc1ed3c41
  version: 9
