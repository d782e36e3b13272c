"""GA-BP surrogate plus NSGA-II optimisation of seat stiffness and damping, as a ROS 2 service."""
