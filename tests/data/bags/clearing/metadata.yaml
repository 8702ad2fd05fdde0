rosbag2_bagfile_information:
  version: 9
  storage_identifier: mcap
  duration:
    nanoseconds: 500000000
  starting_time:
    nanoseconds_since_epoch: 1700000000000000000
  message_count: 27
  topics_with_message_count:
    - topic_metadata:
        name: /booster_state
        type: nosecap_msgs/msg/BoosterState
        serialization_format: cdr
        offered_qos_profiles:
          - history: keep_last
            depth: 10
            reliability: best_effort
            durability: volatile
            deadline:
              sec: 9223372036
              nsec: 854775807
            lifespan:
              sec: 9223372036
              nsec: 854775807
            liveliness: automatic
            liveliness_lease_duration:
              sec: 9223372036
              nsec: 854775807
            avoid_ros_namespace_conventions: false
        type_description_hash: RIHS01_28f952bb96625cc900ca8e44403dcde11a6e7ccecd4899b06143b784f22bce56
      message_count: 26
    - topic_metadata:
        name: /separation_command
        type: nosecap_msgs/msg/SeparationCommand
        serialization_format: cdr
        offered_qos_profiles:
          - history: keep_last
            depth: 10
            reliability: reliable
            durability: volatile
            deadline:
              sec: 9223372036
              nsec: 854775807
            lifespan:
              sec: 9223372036
              nsec: 854775807
            liveliness: automatic
            liveliness_lease_duration:
              sec: 9223372036
              nsec: 854775807
            avoid_ros_namespace_conventions: false
        type_description_hash: RIHS01_9478a61e88f03d75703bb403fcc60bb2072b1ad36e8a066ebb5e77b51f8491cb
      message_count: 1
  compression_format: ""
  compression_mode: ""
  relative_file_paths:
    - clearing_0.mcap
  files:
    - path: clearing_0.mcap
      starting_time:
        nanoseconds_since_epoch: 1700000000000000000
      duration:
        nanoseconds: 500000000
      message_count: 27
  custom_data: ~
  ros_distro: jazzy