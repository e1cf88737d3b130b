"""borfeo: Bayesian optimization of robot facial expressions (ROS-free core)."""

__version__ = "0.1.0"
