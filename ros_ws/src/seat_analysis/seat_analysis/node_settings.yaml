# seat_analysis.node_settings: the analyzer node's own settings.
# One mapping a setting, in table order (seat_common.settings.load_specs).

floor_topic:
  type: string
  default: floor/imu
  unit: '-'
  description: floor (input) acceleration topic; relative names resolve in the node namespace

seat_topic:
  type: string
  default: cushion/imu
  unit: '-'
  description: seat-surface (cushion, output) acceleration topic

message_type:
  type: string
  default: imu
  unit: '-'
  description: 'type of both acceleration topics: imu (sensor_msgs/Imu linear_acceleration) or accel_stamped
    (geometry_msgs/AccelStamped accel.linear)'
  choices: [imu, accel_stamped]

axis:
  type: string
  default: z
  unit: '-'
  description: 'acceleration axis analysed (REP 145: z is vertical, gravity is removed by the analysis)'
  choices: [x, 'y', z]

excitation_topic:
  type: string
  default: excitation/frequency
  unit: '-'
  description: std_msgs/Float64 instantaneous excitation frequency, a hint for method auto (empty
    = not subscribed)

qos_depth:
  type: int
  default: 5000
  unit: '-'
  description: keep-last depth of the sensor-data input subscriptions (must hold a publisher's batch)
  minimum: 10
  maximum: 100000

update_rate_hz:
  type: double
  default: 2.0
  unit: Hz
  description: rate of the published results (an update is also published as soon as a new Welch segment
    completes)
  minimum: 0.1
  maximum: 50.0

process_rate_hz:
  type: double
  default: 50.0
  unit: Hz
  description: rate at which received samples are folded into the averages; sets the latency of the
    update after a completed segment
  minimum: 1.0
  maximum: 200.0

stale_timeout_s:
  type: double
  default: 2.0
  unit: s
  description: diagnostics turn STALE when a stream delivers nothing new for this long (node clock)
  minimum: 0.1
  maximum: 3600.0

idle_flush_s:
  type: double
  default: 1.0
  unit: s
  description: when both inputs deliver nothing new for this long (steady wall time), the result is
    published once more with the samples still held back for alignment, so it covers the whole record
    as analyze_bag's does (0 = never)
  minimum: 0.0
  maximum: 3600.0

publish_diagnostics:
  type: bool
  default: true
  unit: '-'
  description: publish the status and every metric on /diagnostics

diagnostics_period_s:
  type: double
  default: 1.0
  unit: s
  description: period of the /diagnostics status
  minimum: 0.1
  maximum: 60.0

baseline:
  type: string
  default: ''
  unit: '-'
  description: 'the healthy seat (an analyze_bag JSON or a calibrated seat YAML): condition monitoring
    on the condition topic and /diagnostics (empty = off)'

condition_period_s:
  type: double
  default: 60.0
  unit: s
  description: period of the condition assessment with identification of K1 and C1 (steady time)
  minimum: 5.0
  maximum: 86400.0

condition_window_s:
  type: double
  default: 120.0
  unit: s
  description: newest aligned record kept for the identification
  minimum: 10.0
  maximum: 3600.0
