# seat_sim.excitations.common: run settings more than one excitation kind reads.
# One mapping a setting, in table order (seat_common.settings.load_specs).

amplitude_mm:
  type: double
  default: 5.0
  unit: mm
  description: floor displacement amplitude
  minimum: 0.0
  maximum: 500.0

rms_mps2:
  type: double
  default: 2.0
  unit: m/s^2
  description: floor acceleration r.m.s.
  minimum: 0.0
  maximum: 100.0

f_start:
  type: double
  default: 0.5
  unit: Hz
  description: sweep start frequency
  minimum: 0.01
  maximum: 500.0

f_end:
  type: double
  default: 20.0
  unit: Hz
  description: sweep end frequency
  minimum: 0.01
  maximum: 500.0

sweep_duration:
  type: double
  default: 60.0
  unit: s
  description: length of one sweep
  minimum: 0.1
  maximum: 86400.0

seed:
  type: int
  default: 0
  unit: '-'
  description: random generator seed, replayed by reset
  minimum: 0
  maximum: 2147483647  # 2**31 - 1
