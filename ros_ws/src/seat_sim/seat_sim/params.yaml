# seat_sim.params: the seat model parameters (PARAM_SPECS).
# One mapping a setting, in table order (seat_common.settings.load_specs).
# gravity: default given in code (seat_common.topics.STANDARD_GRAVITY).
# friction: choices given in code (FRICTION_MODES).

K1:
  type: double
  default: 21660.0
  unit: N/m
  description: air spring stiffness (paper K1)
  minimum: 1000.0
  maximum: 1000000.0

C1:
  type: double
  default: 3598.0
  unit: N s/m
  description: damper damping coefficient (paper C1)
  minimum: 0.0
  maximum: 100000.0

K2:
  type: double
  default: 56470.0
  unit: N/m
  description: cushion equivalent stiffness (paper K2)
  minimum: 1000.0
  maximum: 1000000.0

C2:
  type: double
  default: 336.1
  unit: N s/m
  description: cushion equivalent damping (paper C2)
  minimum: 0.0
  maximum: 20000.0

frame_mass:
  type: double
  default: 27.0
  unit: kg
  description: suspended seat frame mass m1 (frame, backrest, cushion pan)
  minimum: 1.0
  maximum: 200.0

load_mass:
  type: double
  default: 50.0
  unit: kg
  description: test mass / occupant m2 resting on the cushion
  minimum: 1.0
  maximum: 300.0

l1:
  type: double
  default: 0.2
  unit: m
  description: scissor bar segment above the crossing O
  minimum: 0.01
  maximum: 2.0

l2:
  type: double
  default: 0.2
  unit: m
  description: scissor bar segment below the crossing O (lever arm of K1, C1)
  minimum: 0.01
  maximum: 2.0

suspension_height:
  type: double
  default: 0.215
  unit: m
  description: vertical distance between lower and upper scissor pivots; sets alpha
  minimum: 0.005
  maximum: 2.0

theta:
  type: double
  default: 1.75
  unit: rad
  description: damper mounting angle to the base plate
  minimum: 0.0
  maximum: 3.141592653589793  # pi

mu:
  type: double
  default: 0.1
  unit: '1'
  description: friction coefficient at the sliding joint B
  minimum: 0.0
  maximum: 0.9

friction:
  type: string
  default: coulomb
  unit: '-'
  description: 'friction model: coulomb (slider friction mu N, N from the scissor mechanics with gravity
    and the dynamic load; stick and slip), none (paper''s original model), equivalent (paper''s Eq.
    11 linear friction damping)'

slider_load_share:
  type: double
  default: 0.5
  unit: '1'
  description: 'share of the suspension load carried by the sliding joint (Eq. 5: 1/2)'
  minimum: 0.0
  maximum: 1.0

presliding_displacement:
  type: double
  default: 0.001
  unit: m
  description: 'coulomb mode: relative travel at which slider friction is fully developed (stick stiffness
    = friction force / this)'
  minimum: 1.0e-06
  maximum: 0.01

stroke:
  type: double
  default: 0.05
  unit: m
  description: 'coulomb mode: suspension travel from mid-ride to an end stop'
  minimum: 0.001
  maximum: 0.5

buffer_stiffness:
  type: double
  default: 200000.0
  unit: N/m
  description: 'coulomb mode: end-stop buffer stiffness'
  minimum: 0.0
  maximum: 10000000.0

gravity:
  type: double
  unit: m/s^2
  description: gravitational acceleration (loads the slider)
  minimum: 0.0
  maximum: 20.0

air_spring:
  type: string
  default: levelled
  unit: '-'
  description: 'air spring model: levelled (self-levelling, polytropic gas: K1 follows the load and
    the ride height), constant (K1 at every load and height, the paper''s model)'
  choices: [levelled, constant]

air_spring_area:
  type: double
  default: 0.0064
  unit: m^2
  description: 'levelled air spring: effective area at the reference height'
  minimum: 0.0001
  maximum: 0.1

air_spring_area_gradient:
  type: double
  default: -0.016
  unit: m^2/m
  description: 'levelled air spring: change of effective area per metre of spring extension (negative:
    the area shrinks as the spring extends, as in a convoluted bellows)'
  minimum: -1.0
  maximum: 1.0

polytropic_index:
  type: double
  default: 1.4
  unit: '1'
  description: 'levelled air spring: polytropic index of the gas (1 isothermal, 1.4 adiabatic)'
  minimum: 1.0
  maximum: 1.67

reference_load_mass:
  type: double
  default: 50.0
  unit: kg
  description: load_mass at which K1 is the air spring's stiffness (levelled air spring)
  minimum: 1.0
  maximum: 300.0

reference_height:
  type: double
  default: 0.215
  unit: m
  description: suspension_height at which K1 is the air spring's stiffness (levelled air spring)
  minimum: 0.005
  maximum: 2.0
