"""The friction-damped air-spring scissor seat model, its inputs, the simulator and its CLIs."""
