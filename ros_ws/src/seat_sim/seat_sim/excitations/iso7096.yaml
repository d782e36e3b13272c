# seat_sim.excitations.iso7096: the ISO 7096 input's own run setting.
# One mapping a setting, in table order (seat_common.settings.load_specs).
# em_class: choices given in code (the classes of ISO7096_CLASSES).

em_class:
  type: string
  default: EM1
  unit: '-'
  description: ISO 7096 input spectral class
