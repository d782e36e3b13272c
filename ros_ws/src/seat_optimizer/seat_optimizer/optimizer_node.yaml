# seat_optimizer.optimizer_node: the optimizer node's own settings.
# One mapping a setting, in table order (seat_common.settings.load_specs).

simulator_node:
  type: string
  default: /seat/simulator
  unit: '-'
  description: node whose set_parameters service `apply` calls (relative names resolve in this node's
    namespace)

apply_timeout_s:
  type: double
  default: 5.0
  unit: s
  description: how long `apply` waits for the simulator's set_parameters service to come up and to
    answer
  minimum: 0.1
  maximum: 600.0

progress_rate_hz:
  type: double
  default: 10.0
  unit: Hz
  description: maximum rate of optimizer/progress within a stage (the first report of a stage and
    the final state are always published)
  minimum: 0.1
  maximum: 100.0

diagnostics_period_s:
  type: double
  default: 1.0
  unit: s
  description: period of the /diagnostics status
  minimum: 0.1
  maximum: 60.0
