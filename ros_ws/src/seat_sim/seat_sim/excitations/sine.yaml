# seat_sim.excitations.sine: the sine dwell's own run setting.
# One mapping a setting, in table order (seat_common.settings.load_specs).

frequency:
  type: double
  default: 2.0
  unit: Hz
  description: sine dwell frequency
  minimum: 0.01
  maximum: 500.0
