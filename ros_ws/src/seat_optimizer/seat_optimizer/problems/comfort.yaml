# seat_optimizer.problems.comfort: the comfort problem's settings.
# One mapping a setting, in table order (seat_common.settings.load_specs).

input:
  type: string
  default: EM3
  unit: '-'
  description: 'comfort: floor input, an ISO 7096 input spectral class EM1..EM9 or a rosbag2 bag directory
    holding the vehicle''s floor acceleration'

input_topic:
  type: string
  default: /seat/floor/imu
  unit: '-'
  description: 'comfort: floor Imu topic of an input bag (z axis)'

input_rate_hz:
  type: double
  default: 200.0
  unit: Hz
  description: 'comfort: rate of the time-domain model'
  minimum: 100.0
  maximum: 2000.0

input_duration_s:
  type: double
  default: 300.0
  unit: s
  description: 'comfort: length of the realised EM class record (a bag: its own length)'
  minimum: 20.0
  maximum: 3600.0

input_seed:
  type: int
  default: 1
  unit: '-'
  description: 'comfort: seed of the EM class realisation'
  minimum: 0
  maximum: 2147483647  # 2**31 - 1

occupant_masses_kg:
  type: string
  default: 52,103  # light 52-55 kg, heavy 98-103 kg test persons (ISO 7096 8.3)
  unit: kg
  description: 'comfort: comma-separated occupant masses on the cushion; each measure is its worst
    case over them (ISO 7096 light and heavy test persons)'

comfort_evaluation:
  type: string
  default: time_domain
  unit: '-'
  description: 'comfort: true model, time_domain (friction model simulated under the input and the
    damping test''s dwell) or linearised (equivalent linearisation and harmonic balance; the fast
    path, vectorised for a reference front)'
  choices: [time_domain, linearised]

damping_test_mass_kg:
  type: double
  default: 75.0
  unit: kg
  description: 'ISO 7096 damping test: inert mass'
  minimum: 20.0
  maximum: 200.0

damping_test_amplitude_mm:
  type: double
  default: 20.0
  unit: mm
  description: 'damping test: floor displacement amplitude (40 % of the +-50 mm stroke peak to peak)'
  minimum: 1.0
  maximum: 100.0

tr_limit:
  type: double
  default: 1.5
  unit: '1'
  description: 'damping test: largest transmissibility at resonance'
  minimum: 1.0
  maximum: 5.0

sag_limit_mm:
  type: double
  default: 40.0
  unit: mm
  description: largest static cushion sag under the heaviest occupant (half of an 80 mm cushion)
  minimum: 1.0
  maximum: 200.0

damping_ratio_min:
  type: double
  default: 0.05
  unit: '1'
  description: smallest damping ratio of suspension and cushion
  minimum: 0.0
  maximum: 2.0

damping_ratio_max:
  type: double
  default: 1.0
  unit: '1'
  description: largest damping ratio of suspension and cushion
  minimum: 0.1
  maximum: 5.0
