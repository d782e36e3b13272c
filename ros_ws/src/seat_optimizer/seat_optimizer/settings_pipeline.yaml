# seat_optimizer.settings: accuracy, NSGA-II, decision, verification / infill, reference, compute.
# One mapping a setting, in table order (seat_common.settings.load_specs).
# decision: choices given in code (fronts.DECISION_RULES).

# ---- accuracy
accuracy_seeds:
  type: int
  default: 1
  unit: '-'
  description: 'independent training runs for the accuracy figures, besides the model optimised on
    (0: no CV / run spread; the paper pipeline: 10, Table 4; a GP''s runs differ only in their hyperparameter
    restarts)'
  minimum: 0
  maximum: 100

cv_folds:
  type: int
  default: 5
  unit: '-'
  description: k of the repeated k-fold cross-validation
  minimum: 2
  maximum: 100

cv_repeats:
  type: int
  default: 2
  unit: '-'
  description: 'repetitions of the k-fold partition (0: no CV)'
  minimum: 0
  maximum: 100

holdout_samples:
  type: int
  default: 100
  unit: '-'
  description: 'fresh true simulations (independent LHS) to test the surrogates on (0: none)'
  minimum: 0
  maximum: 100000

# ---- NSGA-II
nsga_population:
  type: int
  default: 50
  unit: '-'
  description: 'NSGA-II population (paper: 50)'
  minimum: 4
  maximum: 10000

nsga_generations:
  type: int
  default: 300
  unit: '-'
  description: 'NSGA-II generations (paper: 100; the improved pipeline: 300, each search on the surrogate
    converged along the active constraints)'
  minimum: 1
  maximum: 100000

nsga_final_population:
  type: int
  default: 100
  unit: '-'
  description: 'population of the last NSGA-II run on the surrogate, the front the verification picks
    from (0: nsga_population; the improved pipeline: 100, twice its verified designs, so they spread
    evenly along a denser front; the paper pipeline: 0)'
  minimum: 0
  maximum: 10000

nsga_start:
  type: string
  default: front
  unit: '-'
  description: 'initial population of each NSGA-II run on the surrogate: random (pymoo''s) or front
    (the simulated designs on the feasible non-dominated front, in the searched region, up to half
    the population spread evenly, the rest random; the paper pipeline: random)'
  choices: [random, front]

nsga_crossover:
  type: double
  default: 0.9
  unit: '1'
  description: 'SBX: probability that a mating pair is crossed (paper: 0.9)'
  minimum: 0.0
  maximum: 1.0

nsga_crossover_eta:
  type: double
  default: 15.0
  unit: '1'
  description: SBX distribution index eta_c
  minimum: 1.0
  maximum: 100.0

nsga_mutation:
  type: double
  default: 0.1
  unit: '1'
  description: 'polynomial mutation probability (paper: 0.1), per variable or per individual (nsga_mutation_per)'
  minimum: 0.0
  maximum: 1.0

nsga_mutation_eta:
  type: double
  default: 20.0
  unit: '1'
  description: polynomial mutation distribution index eta_m
  minimum: 1.0
  maximum: 100.0

nsga_mutation_per:
  type: string
  default: variable
  unit: '-'
  description: 'what nsga_mutation applies to: variable (PM(prob=1, prob_var=p)) or individual (pymoo''s
    PM(prob=p))'
  choices: [variable, individual]

surrogate_sd_penalty:
  type: double
  default: 0.0
  unit: sd
  description: 'NSGA-II on a surrogate with a predictive sd (GA-BP ensemble, GP) minimises each objective
    at the prediction plus this many sds, and meets each limit on that pessimistic side (0: on the
    predictions; the paper pipeline: 1)'
  minimum: 0.0
  maximum: 10.0

closed_forms:
  type: string
  default: exact
  unit: '-'
  description: 'outputs the problem computes in closed form (comfort: the cushion sag and the damping
    ratios): exact (evaluated on every design NSGA-II sees; the surrogate models the others) or surrogate
    (modelled like the others)'
  choices: [exact, surrogate]

surrogate_trend:
  type: string
  default: none
  unit: '-'
  description: 'physical: for the outputs the problem approximates cheaply (comfort in the time domain:
    its linearised path: SEAT, r.m.s. and peak travel by the equivalent linearisation, the peak at
    most the stroke, the damping test by harmonic balance) the surrogate models the ratio of the true output to that approximation, which NSGA-II
    evaluates on every design (the paper pipeline; the paper problem has none); none: the surrogate
    models the outputs themselves'
  choices: [none, physical]

# ---- decision
decision:
  type: string
  default: auto
  unit: '-'
  description: 'rule picking one design from the front: knee, asf, improve (the lowest first objective
    among the designs no worse than the base seat in the other), auto (the problem''s own: knee for
    paper, improve for comfort)'

asf_weights:
  type: string
  default: 0.5,0.5
  unit: '1'
  description: 'ASF weights for (TR, f): a larger weight tolerates more of that objective'

decide_on:
  type: string
  default: verified
  unit: '-'
  description: 'front the rule picks from: verified (simulated values) or predicted (surrogate values,
    the paper''s way)'
  choices: [verified, predicted]

# ---- verification / infill
verify_points:
  type: int
  default: 50
  unit: '-'
  description: 'predicted-front designs simulated on the true model (which ones: verify_selection; 0:
    all of it; the paper pipeline: 50)'
  minimum: 0
  maximum: 10000

verify_selection:
  type: string
  default: hypervolume
  unit: '-'
  description: 'which predicted-front designs the verification simulates: spread (evenly along the
    front) or hypervolume (the decision rule''s design, then one at a time the design predicted to
    add the most hypervolume to the designs verified before, the base seat the reference point;
    evenly spread when none adds any; the paper pipeline: spread)'
  choices: [spread, hypervolume]

infill_rounds:
  type: int
  default: 6
  unit: '-'
  description: 'rounds of: NSGA-II on the surrogate, simulate the front, add to the training set,
    refit (0: none, the paper''s pipeline)'
  minimum: 0
  maximum: 100

infill_points:
  type: int
  default: 5
  unit: '-'
  description: front designs simulated and added per infill round
  minimum: 1
  maximum: 10000

front_pool:
  type: string
  default: all_verified
  unit: '-'
  description: 'verified designs the reported front is filtered from: all_verified (every surrogate-proposed
    design simulated in the run: infill rounds and the final verification, each with its prediction
    from the surrogate that proposed it) or final (the final verification only)'
  choices: [all_verified, final]

front_region:
  type: string
  default: improving
  unit: '-'
  description: 'part of the front NSGA-II on the surrogate searches and infill rounds and the verification
    spread their simulations over: whole, or improving (only designs predicted to improve on the base
    seat in every objective: the region the hypervolume counts; the whole front when none is)'
  choices: [whole, improving]

infill_selection:
  type: string
  default: spread
  unit: '-'
  description: 'which front designs an infill round simulates: spread (evenly along the front) or
    uncertainty (GP only: the largest predictive standard deviations, plus both extremes)'
  choices: [spread, uncertainty]

# ---- reference / hypervolume
reference_front:
  type: bool
  default: false
  unit: '-'
  description: also run NSGA-II directly on the true model (linear modes) for the hypervolume ratio

reference_population:
  type: int
  default: 500
  unit: '-'
  description: population of the reference run (10x the paper's 50)
  minimum: 4
  maximum: 100000

reference_generations:
  type: int
  default: 1000
  unit: '-'
  description: 'generations of the reference run (10x the paper''s 100; with the population: 100x
    the budget)'
  minimum: 1
  maximum: 1000000

# ---- compute
torch_threads:
  type: int
  default: 1
  unit: '-'
  description: 'torch intra-op threads during the run (the networks are tiny: one thread is fastest)'
  minimum: 1
  maximum: 64
