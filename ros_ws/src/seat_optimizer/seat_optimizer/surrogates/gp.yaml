# seat_optimizer.surrogates.gp: the GP surrogate's settings.
# One mapping a setting, in table order (seat_common.settings.load_specs).
# gp_kernel: choices given in code (GP_KERNELS).

gp_kernel:
  type: string
  default: matern32
  unit: '-'
  description: GP kernel (ARD); TR is the larger of two modal peaks, with kinks where they swap, which
    the rougher Matern-3/2 follows best

gp_restarts:
  type: int
  default: 3
  unit: '-'
  description: random restarts of the GP hyperparameter fit
  minimum: 0
  maximum: 50

gp_output_transform:
  type: string
  default: log
  unit: '-'
  description: GP models log(TR), log(f) or the values
  choices: [log, none]
