"""Surrogate (GP + infill by default; the paper's GA-BP) plus NSGA-II optimisation of seat
stiffness and damping, as a ROS 2 service.
"""
