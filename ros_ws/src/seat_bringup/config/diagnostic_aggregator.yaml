# diagnostic_aggregator analyzers for the seatvib suite (ROS 2 Jazzy aggregator_node, whose
# node is named "analyzers"):
#   ros2 run diagnostic_aggregator aggregator_node --ros-args --params-file \
#     $(ros2 pkg prefix seat_bringup)/share/seat_bringup/config/diagnostic_aggregator.yaml
# Every seatvib status is named "<fully qualified node name>: <task>" (seat_common.ros
# status_name), e.g. "/seat_a/simulator: simulator", so each seat keeps its own entry
# under /diagnostics_agg; a simulator or analyzer that stops publishing goes stale.
analyzers:
  ros__parameters:
    path: Seatvib
    simulators:
      type: diagnostic_aggregator/GenericAnalyzer
      path: Simulators
      contains: [': simulator']
    seat_analyzers:
      type: diagnostic_aggregator/GenericAnalyzer
      path: Analyzers
      contains: [': analyzer']
    optimizers:
      type: diagnostic_aggregator/GenericAnalyzer
      path: Optimizers
      contains: [': optimizer']
