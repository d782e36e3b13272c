# seat_sim.excitations.replay: the bag replay's run settings.
# One mapping a setting, in table order (seat_common.settings.load_specs).

replay_bag:
  type: string
  default: ''
  unit: '-'
  description: rosbag2 bag (directory, .mcap or .db3) holding the floor acceleration to replay

replay_topic:
  type: string
  default: /seat/floor/imu
  unit: '-'
  description: sensor_msgs/Imu or geometry_msgs/AccelStamped topic in replay_bag, z axis
