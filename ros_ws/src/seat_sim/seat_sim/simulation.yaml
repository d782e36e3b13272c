# seat_sim.simulation: the simulator's own run settings.
# One mapping a setting, in table order (seat_common.settings.load_specs).

rate:
  type: double
  default: 500.0
  unit: Hz
  description: sample rate of the simulation and of every published sample
  minimum: 50.0
  maximum: 2000.0

loop:
  type: bool
  default: true
  unit: '-'
  description: 'restart a finite excitation (sweeps, replay) when it ends; false: the floor rests
    after the end'

realtime:
  type: bool
  default: true
  unit: '-'
  description: 'true: publish in step with the clock; false: run speed_factor times faster and publish
    the simulated time on /clock'

speed_factor:
  type: double
  default: 10.0
  unit: '1'
  description: simulated seconds per wall-clock second when realtime is false
  minimum: 0.01
  maximum: 1000.0

tick_period:
  type: double
  default: 0.02
  unit: s
  description: 'publishing period: the samples due are published in one batch per tick'
  minimum: 0.001
  maximum: 1.0

autostart:
  type: bool
  default: true
  unit: '-'
  description: start publishing at launch (else wait for the start service)
  read_only: true

floor_frame_id:
  type: string
  default: floor_imu_link
  unit: '-'
  description: header.frame_id of floor/imu

cushion_frame_id:
  type: string
  default: cushion_imu_link
  unit: '-'
  description: header.frame_id of cushion/imu
