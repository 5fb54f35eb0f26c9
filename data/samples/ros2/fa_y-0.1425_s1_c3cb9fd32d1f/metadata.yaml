rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data:
    climb.trial: '{"trial_id": "c3cb9fd32d1f", "strategy": "fa", "y0_m": "-0.1425",
      "seed": "1", "termination_reason": "duration", "recorder_outcome": "not_climbed",
      "climb_version": "0.1.0", "pybullet_version": "3.2.7", "schema_version": "3"}'
  duration:
    nanoseconds: 20000000400
  files:
  - duration:
      nanoseconds: 20000000400
    message_count: 9606
    path: fa_y-0.1425_s1_c3cb9fd32d1f.mcap
    starting_time:
      nanoseconds_since_epoch: 0
  message_count: 9606
  relative_file_paths:
  - fa_y-0.1425_s1_c3cb9fd32d1f.mcap
  ros_distro: rosbags
  starting_time:
    nanoseconds_since_epoch: 0
  storage_identifier: mcap
  topics_with_message_count:
  - message_count: 1
    topic_metadata:
      name: /robot_description
      offered_qos_profiles: []
      serialization_format: cdr
      type: std_msgs/msg/String
      type_description_hash: 
        RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18
  - message_count: 1201
    topic_metadata:
      name: /tf
      offered_qos_profiles: []
      serialization_format: cdr
      type: tf2_msgs/msg/TFMessage
      type_description_hash: 
        RIHS01_e369d0f05a23ae52508854b66f6aa0437f3449d652e8cbf22d5abe85d020f087
  - message_count: 1201
    topic_metadata:
      name: /robot/odom
      offered_qos_profiles: []
      serialization_format: cdr
      type: nav_msgs/msg/Odometry
      type_description_hash: 
        RIHS01_3cc97dc7fb7502f8714462c526d369e35b603cfc34d946e3f2eda2766dfec6e0
  - message_count: 1201
    topic_metadata:
      name: /sphere/odom
      offered_qos_profiles: []
      serialization_format: cdr
      type: nav_msgs/msg/Odometry
      type_description_hash: 
        RIHS01_3cc97dc7fb7502f8714462c526d369e35b603cfc34d946e3f2eda2766dfec6e0
  - message_count: 4801
    topic_metadata:
      name: /contacts
      offered_qos_profiles: []
      serialization_format: cdr
      type: gazebo_msgs/msg/ContactsState
      type_description_hash: 
        RIHS01_1dc585e627c16551e50102b983ec513212ef81bad3b9e9f2423f549df190a40c
  - message_count: 1201
    topic_metadata:
      name: /tracks/command
      offered_qos_profiles: []
      serialization_format: cdr
      type: std_msgs/msg/Float64MultiArray
      type_description_hash: 
        RIHS01_1025ddc6b9552d191f89ef1a8d2f60f3d373e28b283d8891ddcc974e8c55397f
  version: 9
