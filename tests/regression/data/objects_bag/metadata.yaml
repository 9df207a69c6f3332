rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data: null
  duration:
    nanoseconds: 11012000000
  files:
  - duration:
      nanoseconds: 11012000000
    message_count: 60
    path: objects_bag.mcap
    starting_time:
      nanoseconds_since_epoch: 1000000000
  message_count: 60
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
      offered_qos_profiles: []
      serialization_format: cdr
      type: gbc_interfaces/msg/ObjectMesh
      type_description_hash: 
        RIHS01_428109c957d2f269a2157ca2900a84308f5eb64be86801e1cd0459b271724908
  - message_count: 12
    topic_metadata:
      name: /gbc/fitted
      offered_qos_profiles: []
      serialization_format: cdr
      type: gbc_interfaces/msg/SegmentedObject
      type_description_hash: 
        RIHS01_1c3a5f2828a0a65ef330294e2f0d5ba6f684f2d4e184ccb2ad69a0ab55fbfa00
  - message_count: 12
    topic_metadata:
      name: /gbc/grasp
      offered_qos_profiles: []
      serialization_format: cdr
      type: gbc_interfaces/msg/Grasp
      type_description_hash: 
        RIHS01_5f88b3e53f7d954ca7fcb9c4afc62518196eecb0a98313e5bd794fb3f541f1c2
  - message_count: 12
    topic_metadata:
      name: /gbc/handled
      offered_qos_profiles: []
      serialization_format: cdr
      type: gbc_interfaces/msg/SegmentedObject
      type_description_hash: 
        RIHS01_1c3a5f2828a0a65ef330294e2f0d5ba6f684f2d4e184ccb2ad69a0ab55fbfa00
  - message_count: 12
    topic_metadata:
      name: /gbc/segmented
      offered_qos_profiles: []
      serialization_format: cdr
      type: gbc_interfaces/msg/SegmentedObject
      type_description_hash: 
        RIHS01_1c3a5f2828a0a65ef330294e2f0d5ba6f684f2d4e184ccb2ad69a0ab55fbfa00
  version: 9
