# seat_analysis.condition.settings: the condition settings.
# One mapping a setting, in table order (seat_common.settings.load_specs).

damper_worn_pct:
  type: double
  default: 20.0
  unit: '%'
  description: finding 'damper worn' when the identified C1 is this far below the baseline's
  minimum: 1.0
  maximum: 95.0

air_spring_leak_pct:
  type: double
  default: 15.0
  unit: '%'
  description: finding 'air spring leaking' when the identified K1 is this far below the baseline's
  minimum: 1.0
  maximum: 95.0

resonance_shift_limit_pct:
  type: double
  default: 10.0
  unit: '%'
  description: WARN when the resonance frequency moved this far from the baseline's
  minimum: 0.1
  maximum: 1000.0

damping_change_limit_pct:
  type: double
  default: 25.0
  unit: '%'
  description: WARN when the damping ratio changed this much from the baseline's
  minimum: 0.1
  maximum: 1000.0

peak_change_limit_pct:
  type: double
  default: 15.0
  unit: '%'
  description: WARN when the peak transmissibility changed this much from the baseline's
  minimum: 0.1
  maximum: 1000.0

identifier:
  type: string
  default: ''
  unit: '-'
  description: identification plugin (entry point group seat_analysis.identifiers; empty = the first
    installed)
