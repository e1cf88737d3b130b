"""The robot and its safety: the robot file, what a command may be, the
parameter space over its axes, how a move is played, and the bridge's core
(arrival, lease, faults). Nothing here knows a particular robot: that is
config/<robot>.yaml."""
