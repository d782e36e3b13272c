# seat_optimizer.problems.paper: the paper problem's settings.
# One mapping a setting, in table order (seat_common.settings.load_specs).

sweep_rate_hz:
  type: double
  default: 200.0
  unit: Hz
  description: 'coulomb: sample rate of the simulated rig sweep'
  minimum: 50.0
  maximum: 2000.0

sweep_duration_s:
  type: double
  default: 120.0
  unit: s
  description: 'coulomb: length of the rig sweep'
  minimum: 10.0
  maximum: 3600.0

sweep_rms_mps2:
  type: double
  default: 2.0
  unit: m/s^2
  description: 'coulomb: floor acceleration r.m.s. of the sweep (Table 2: 2)'
  minimum: 0.01
  maximum: 50.0
