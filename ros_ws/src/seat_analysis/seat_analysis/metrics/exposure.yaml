# seat_analysis.metrics.exposure: the daily exposure metrics' analysis settings.
# One mapping a setting, in table order (seat_common.settings.load_specs).
# a8_action_mps2: default given in code (seat_analysis.exposure.A8_ACTION_MPS2).
# a8_limit_mps2: default given in code (seat_analysis.exposure.A8_LIMIT_MPS2).
# vdv_action_mps175: default given in code (seat_analysis.exposure.VDV_ACTION_MPS175).
# vdv_limit_mps175: default given in code (seat_analysis.exposure.VDV_LIMIT_MPS175).

daily_exposure_h:
  type: double
  default: 8.0
  unit: h
  description: daily exposure duration T of A(8) and the daily VDV (Directive 2002/44/EC)
  minimum: 0.01
  maximum: 24.0

a8_action_mps2:
  type: double
  unit: m/s^2
  description: A(8) exposure action value
  minimum: 0.01
  maximum: 10.0

a8_limit_mps2:
  type: double
  unit: m/s^2
  description: A(8) exposure limit value
  minimum: 0.01
  maximum: 10.0

vdv_action_mps175:
  type: double
  unit: m/s^1.75
  description: daily VDV exposure action value
  minimum: 0.1
  maximum: 200.0

vdv_limit_mps175:
  type: double
  unit: m/s^1.75
  description: daily VDV exposure limit value
  minimum: 0.1
  maximum: 200.0
