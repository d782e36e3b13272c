# seat_optimizer.surrogates.gabp: the GA-BP surrogate's settings (defaults: the paper's Table 3).
# One mapping a setting, in table order (seat_common.settings.load_specs).

hidden_neurons:
  type: int
  default: 5
  unit: '-'
  description: 'hidden layer size of the 4-H-2 network (paper: 5, 37 weights)'
  minimum: 1
  maximum: 64

ga_population:
  type: int
  default: 50
  unit: '-'
  description: 'GA population of network weight vectors (Table 3: 50)'
  minimum: 4
  maximum: 10000

ga_generations:
  type: int
  default: 100
  unit: '-'
  description: 'GA generations (Table 3: 100)'
  minimum: 0
  maximum: 100000

ga_crossover:
  type: double
  default: 0.8
  unit: '1'
  description: 'probability that a pair of GA parents is recombined (Table 3: 0.8)'
  minimum: 0.0
  maximum: 1.0

ga_mutation:
  type: double
  default: 0.1
  unit: '1'
  description: 'probability that each gene of a GA child is mutated (Table 3: 0.1)'
  minimum: 0.0
  maximum: 1.0

bp_epochs:
  type: int
  default: 1000
  unit: '-'
  description: 'backpropagation epochs from the best GA individual (Table 3: 1000)'
  minimum: 0
  maximum: 1000000

learning_rate:
  type: double
  default: 0.01
  unit: '1'
  description: 'backpropagation learning rate (Table 3: 0.01)'
  minimum: 1.0e-06
  maximum: 10.0

bp_optimizer:
  type: string
  default: adam
  unit: '-'
  description: adam (torch.optim.Adam's update) or sgd (plain gradient descent) on the mean squared
    error
  choices: [adam, sgd]

gabp_input_scale:
  type: string
  default: log
  unit: '-'
  description: 'GA-BP inputs normalised to [-1, 1] on a log scale of the design bounds (a natural
    frequency goes as sqrt(K / m), a damping ratio as C / sqrt(K m): near-linear in log K, log C),
    or linearly (the paper''s mapminmax)'
  choices: [log, linear]

gabp_output_transform:
  type: string
  default: log
  unit: '-'
  description: GA-BP models log y of every output positive on all training samples (so a prediction
    is positive), or the values as they are (none, the paper's way)
  choices: [log, none]

gabp_output_layer:
  type: string
  default: bounded
  unit: '-'
  description: 'GA-BP output layer: bounded (B tanh(a / B), B = 1.25: a prediction stays within the
    training range widened by 12.5 % of its span each side, in the transformed units) or linear (the
    paper''s)'
  choices: [bounded, linear]

gabp_weight_decays:
  type: string
  default: 0,1e-4,1e-3,1e-2
  unit: '1'
  description: candidate L2 penalties on the network weights (times their mean square, added to the
    normalised MSE); the one with the lowest k-fold validation error is used

gabp_selection_folds:
  type: int
  default: 5
  unit: '-'
  description: 'k of the cross-validation that chooses the weight decay and the number of BP epochs
    (early stopping) on the training samples (0: the first decay, all epochs)'
  minimum: 0
  maximum: 50

gabp_ensemble:
  type: int
  default: 5
  unit: '-'
  description: 'GA-BP networks trained on all samples with different seeds; the prediction is their
    mean, their spread the predictive sd NSGA-II sees (1: one network, no sd)'
  minimum: 1
  maximum: 50
