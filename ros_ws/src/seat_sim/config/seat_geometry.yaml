# The seat of the paper's Table 1 test before calibration: geometry, friction, masses and
# air spring, the starting point of `calibrate` (its default --params-file). Not fitted to
# Table 1 (docs/calibration.md says why each value is what it is):
#   l1, l2 [m]: scissor bar segments; suspension_height [m]: mid-ride pivot-to-pivot height,
#     alpha = asin(h/(l1+l2)) = 32.5 deg; theta [rad]: damper angle to the base (100 deg).
#   mu: slider friction coefficient at B (greased slide, 0.05-0.15); slider_load_share 1/2
#     (Eq. 5); presliding_displacement [m]: travel of the linkage's compliance (rollers,
#     bushings, bars) before the slider slides, about a millimetre at the seat top.
#   frame_mass, load_mass [kg]: suspended seat and the load on the cushion; Table 1 fixes
#     only their ratio with the foam damping ratio (calibrate --cushion-damping-ratio).
#   air spring: effective area 64 cm^2 (effective diameter 90 mm), polytropic index 1.4
#     (adiabatic at 1-10 Hz), levelled at the reference load and height (those of the
#     Table 1 test); effective-area gradient -0.016 m^2/m: a convoluted bellows losing a
#     quarter of its area over 100 mm of extension (Table 2 cannot identify it).
/**:
  ros__parameters:
    l1: 0.2
    l2: 0.2
    suspension_height: 0.215
    theta: 1.75
    mu: 0.1
    friction: coulomb
    slider_load_share: 0.5
    presliding_displacement: 0.001
    frame_mass: 27.0
    load_mass: 50.0
    stroke: 0.05
    buffer_stiffness: 200000.0
    air_spring: levelled
    air_spring_area: 0.0064
    air_spring_area_gradient: -0.016
    polytropic_index: 1.4
    reference_load_mass: 50.0
    reference_height: 0.215
