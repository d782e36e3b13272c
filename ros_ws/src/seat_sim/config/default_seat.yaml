# seat calibrated by: calibrate ros_ws/src/seat_sim/config/paper_table1.csv -o ros_ws/src/seat_sim/config/default_seat.yaml
# mean |error| 2.95 %, max 6.55 %; leave-one-out mean 4.91 %, max 10.36 %
/**:
  ros__parameters:
    K1: 21660.0
    C1: 3598.0
    K2: 56470.0
    C2: 336.1
    frame_mass: 27.0
    load_mass: 50.0
    l1: 0.2
    l2: 0.2
    suspension_height: 0.215
    theta: 1.75
    mu: 0.1
    friction: coulomb
    slider_load_share: 0.5
    presliding_displacement: 0.001
    stroke: 0.05
    buffer_stiffness: 200000.0
    gravity: 9.80665
    air_spring: levelled
    air_spring_area: 0.0064
    air_spring_area_gradient: -0.016
    polytropic_index: 1.4
    reference_load_mass: 50.0
    reference_height: 0.215
