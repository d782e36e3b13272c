# seat_optimizer.settings: the seat model and the design space (every problem).
# One mapping a setting, in table order (seat_common.settings.load_specs).
# friction: choices given in code (seat_sim.params.FRICTION_MODES).

friction:
  type: string
  default: equivalent
  unit: '-'
  description: 'paper problem: friction model of the true model: none, equivalent (paper''s linear
    friction damping), coulomb (nonlinear; objectives from a simulated rig sweep read by the seat_analysis
    estimator); the comfort problem always runs the friction model (coulomb)'

K1_min_N_per_mm:
  type: double
  default: 20.0
  unit: N/mm
  description: lower bound of the air spring stiffness K1 (Eq. 16)
  minimum: 1.0
  maximum: 1000.0

K1_max_N_per_mm:
  type: double
  default: 90.0
  unit: N/mm
  description: upper bound of K1
  minimum: 1.0
  maximum: 1000.0

C1_min_Ns_per_mm:
  type: double
  default: 1.0
  unit: N s/mm
  description: lower bound of the damper coefficient C1 (Eq. 16 labels it C2)
  minimum: 0.001
  maximum: 100.0

C1_max_Ns_per_mm:
  type: double
  default: 15.0
  unit: N s/mm
  description: upper bound of C1
  minimum: 0.001
  maximum: 100.0

K2_min_N_per_mm:
  type: double
  default: 10.0
  unit: N/mm
  description: lower bound of the cushion stiffness K2
  minimum: 1.0
  maximum: 1000.0

K2_max_N_per_mm:
  type: double
  default: 50.0
  unit: N/mm
  description: upper bound of K2
  minimum: 1.0
  maximum: 1000.0

C2_min_Ns_per_mm:
  type: double
  default: 0.1
  unit: N s/mm
  description: lower bound of the cushion damping C2
  minimum: 0.001
  maximum: 20.0

C2_max_Ns_per_mm:
  type: double
  default: 3.0
  unit: N s/mm
  description: upper bound of C2
  minimum: 0.001
  maximum: 20.0

f_low_hz:
  type: double
  default: 0.5
  unit: Hz
  description: lower edge of the resonance search band (and of the coulomb sweep)
  minimum: 0.05
  maximum: 100.0

f_high_hz:
  type: double
  default: 20.0
  unit: Hz
  description: upper edge of the band (and of the coulomb sweep)
  minimum: 0.1
  maximum: 500.0

seat_params_file:
  type: string
  default: ''
  unit: '-'
  description: 'ROS 2 params YAML with the seat parameters besides the design variables (empty: the
    calibrated default seat, seat_sim SeatParams())'

robust_load_masses_kg:
  type: string
  default: ''
  unit: kg
  description: 'comma-separated test masses; with robust_suspension_heights_m every combination is
    a scenario and each objective is its worst case over them (empty: the base seat''s load_mass only)'

robust_suspension_heights_m:
  type: string
  default: ''
  unit: m
  description: 'comma-separated suspension (seat) heights of the robustness scenarios (empty: the
    base seat''s only)'
