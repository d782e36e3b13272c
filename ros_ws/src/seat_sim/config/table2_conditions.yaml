# Paper Table 2 conditions on the default seat (tools/paper_tables.py, seat_sim.table2).
# Each entry overrides the default seat; run with simulate -p NAME=VALUE ...
min_damping_min_height:
  C1: 5374.0
  suspension_height: 0.1771
  K2: 47290.0
  C2: 307.6
min_damping_intermediate_height:
  C1: 5374.0
  suspension_height: 0.1901
  K2: 47290.0
  C2: 307.6
min_damping_max_height:
  C1: 5374.0
  suspension_height: 0.2011
  K2: 47290.0
  C2: 307.6
medium_damping_min_height:
  C1: 5374.0
  suspension_height: 0.1771
  K2: 47290.0
  C2: 307.6
medium_damping_intermediate_height:
  C1: 5374.0
  suspension_height: 0.1901
  K2: 47290.0
  C2: 307.6
medium_damping_max_height:
  C1: 5374.0
  suspension_height: 0.2011
  K2: 47290.0
  C2: 307.6
max_damping_min_height:
  C1: 6955.0
  suspension_height: 0.1771
  K2: 47290.0
  C2: 307.6
max_damping_intermediate_height:
  C1: 6955.0
  suspension_height: 0.1901
  K2: 47290.0
  C2: 307.6
max_damping_max_height:
  C1: 6955.0
  suspension_height: 0.2011
  K2: 47290.0
  C2: 307.6
