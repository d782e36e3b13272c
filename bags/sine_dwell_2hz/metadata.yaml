rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data:
    seat_sim.simulate: '{"seat": {"C1": 3598.0, "C2": 336.1, "K1": 21660.0, "K2":
      56470.0, "air_spring": "levelled", "air_spring_area": 0.0064, "air_spring_area_gradient":
      -0.016, "buffer_stiffness": 200000.0, "frame_mass": 27.0, "friction": "coulomb",
      "gravity": 9.80665, "l1": 0.2, "l2": 0.2, "load_mass": 50.0, "mu": 0.1, "polytropic_index":
      1.4, "presliding_displacement": 0.001, "reference_height": 0.215, "reference_load_mass":
      50.0, "slider_load_share": 0.5, "stroke": 0.05, "suspension_height": 0.215,
      "theta": 1.75}, "settings": {"amplitude_mm": 5.0, "autostart": true, "cushion_frame_id":
      "cushion_imu_link", "em_class": "EM1", "excitation": "sine", "f_end": 20.0,
      "f_start": 0.5, "floor_frame_id": "floor_imu_link", "frequency": 2.0, "loop":
      true, "rate": 200.0, "realtime": true, "replay_bag": "", "replay_topic": "/seat/floor/imu",
      "rms_mps2": 2.0, "seed": 0, "speed_factor": 10.0, "sweep_duration": 60.0, "tick_period":
      0.02}}'
  duration:
    nanoseconds: 59995000000
  files:
  - duration:
      nanoseconds: 59995000000
    message_count: 39000
    path: sine_dwell_2hz.mcap
    starting_time:
      nanoseconds_since_epoch: 0
  message_count: 39000
  relative_file_paths:
  - sine_dwell_2hz.mcap
  ros_distro: jazzy
  starting_time:
    nanoseconds_since_epoch: 0
  storage_identifier: mcap
  topics_with_message_count:
  - message_count: 12000
    topic_metadata:
      name: /seat/cushion/imu
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 854775807
          sec: 9223372036
        depth: 1000
        durability: volatile
        history: keep_last
        lifespan:
          nsec: 854775807
          sec: 9223372036
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 854775807
          sec: 9223372036
        reliability: best_effort
      serialization_format: cdr
      type: sensor_msgs/msg/Imu
      type_description_hash: 
        RIHS01_7d9a00ff131080897a5ec7e26e315954b8eae3353c3f995c55faf71574000b5b
  - message_count: 3000
    topic_metadata:
      name: /seat/excitation/frequency
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 854775807
          sec: 9223372036
        depth: 1000
        durability: volatile
        history: keep_last
        lifespan:
          nsec: 854775807
          sec: 9223372036
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 854775807
          sec: 9223372036
        reliability: best_effort
      serialization_format: cdr
      type: std_msgs/msg/Float64
      type_description_hash: 
        RIHS01_705ba9c3d1a09df43737eb67095534de36fd426c0587779bda2bc51fe790182a
  - message_count: 12000
    topic_metadata:
      name: /seat/floor/imu
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 854775807
          sec: 9223372036
        depth: 1000
        durability: volatile
        history: keep_last
        lifespan:
          nsec: 854775807
          sec: 9223372036
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 854775807
          sec: 9223372036
        reliability: best_effort
      serialization_format: cdr
      type: sensor_msgs/msg/Imu
      type_description_hash: 
        RIHS01_7d9a00ff131080897a5ec7e26e315954b8eae3353c3f995c55faf71574000b5b
  - message_count: 12000
    topic_metadata:
      name: /seat/joint_states
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 854775807
          sec: 9223372036
        depth: 1000
        durability: volatile
        history: keep_last
        lifespan:
          nsec: 854775807
          sec: 9223372036
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 854775807
          sec: 9223372036
        reliability: best_effort
      serialization_format: cdr
      type: sensor_msgs/msg/JointState
      type_description_hash: 
        RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e
  version: 9
