# seat_optimizer.settings: the run (executor, sampling) and the pipeline.
# One mapping a setting, in table order (seat_common.settings.load_specs).
# pipeline: choices given in code (auto and the pipelines of presets.PIPELINES).

workers:
  type: int
  default: 2
  unit: '-'
  description: 'processes for true-model evaluations in coulomb mode (linear modes always run serially:
    a design costs less than starting a pool)'
  minimum: 1
  maximum: 64

samples:
  type: int
  default: 20
  unit: '-'
  description: 'designs sampled by Latin hypercube and simulated to train the surrogate (paper: 30)'
  minimum: 4
  maximum: 10000

seed:
  type: int
  default: 0
  unit: '-'
  description: seed of every random choice (same seed, same result)
  minimum: 0
  maximum: 2147483647  # 2**31 - 1

pipeline:
  type: string
  default: auto
  unit: '-'
  description: 'surrogate pipeline the settings not set explicitly take: improved (the defaults: GP,
    20 LHS samples, 6 infill rounds x 5, 50 verified), paper (the paper''s Table 3: GA-BP, 30 samples,
    no infill, 50 verified, sd penalty 1, 10 accuracy runs), auto (the problem''s own: paper for the
    paper problem, improved otherwise); a node parameter counts as set when it differs from its default'
