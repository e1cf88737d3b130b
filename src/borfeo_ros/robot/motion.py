"""Moves between poses in steps that cannot hurt the robot.

A move is a list of poses, one per controller tick. No axis moves more than
its speed limit allows in one tick, whatever duration was asked for (a short
request is stretched, never obeyed with a jump). Between two safe poses,
bounds and linear limits hold on every interpolated pose (they are convex;
values are floored so sums never grow), but antagonists do not: from x8
active to x9 active would pass through both active. Such a move is planned in
two legs: the outgoing antagonist ramps down to zero while the incoming one
holds at zero, then the incoming one ramps up. The second leg waits at a gate
until the outgoing actuators *measure* released (a pneumatic muscle lags its
command): the bridge opens it from the readings.
"""

import math

from .robot_file import EASINGS
from .safety import validate


def ease(t, easing):
    """The share of a leg done at time share `t` (0..1) for the easing."""
    if easing == "linear":
        return t
    if easing == "smooth":      # smoothstep: zero speed at both ends
        return t * t * (3.0 - 2.0 * t)
    raise ValueError("easing must be one of %s, got %r" % (", ".join(EASINGS), easing))


def max_steps_per_tick(robot, rate):
    """Per axis (0-based list): the most units it may move in one tick at `rate` Hz."""
    return [max(1, int(math.floor(robot.speed_limits[a.id] / float(rate) + 1e-9))) for a in robot.axes]


def _leg(start, target, n, easing):
    poses = []
    for k in range(1, n + 1):
        s = ease(k / float(n), easing)
        poses.append([int(math.floor(a + (b - a) * s + 1e-9)) for a, b in zip(start, target)])
    poses[-1] = list(target)
    return poses


def _largest_step(start, poses):
    worst, previous = [0] * len(start), start
    for pose in poses:
        worst = [max(w, abs(p - q)) for w, p, q in zip(worst, pose, previous)]
        previous = pose
    return worst


def _ticks_for(start, target, max_step, easing, at_least):
    """The fewest ticks (>= at_least) whose steps all stay within max_step."""
    peak = 1.5 if easing == "smooth" else 1.0      # the curve's steepest slope
    n = max([1, at_least] + [int(math.ceil(abs(b - a) * peak / m)) for a, b, m in zip(start, target, max_step)])
    while any(s > m for s, m in zip(_largest_step(start, _leg(start, target, n, easing)), max_step)):
        n += 1
    return n


def handover_pose(robot, start, target):
    """`target` with every incoming antagonist held at zero, or None if no pair switches."""
    mid, switched = list(target), False
    for a, b in robot.antagonists:
        for out_axis, in_axis in ((a, b), (b, a)):
            if start[out_axis - 1] > 0 and target[in_axis - 1] > 0:
                mid[in_axis - 1] = 0
                switched = True
    return mid if switched else None


def plan_legs(robot, start, target, max_step, ticks=1, easing="linear"):
    """The legs of a move from `start` to the safe `target`: [(poses, gate)],
    one pose per tick; `gate` lists the outgoing antagonists (axis ids) that
    must measure released before the leg starts (empty: none to wait for).

    `ticks` is what the caller asked for (duration x rate); the plan takes
    more when the speed limits (`max_step` units per tick, per axis) need it.
    """
    ease(0.0, easing)   # reject an unknown easing before planning
    start, target = [int(v) for v in start], [int(v) for v in target]
    if start == target:
        return []
    mid = handover_pose(robot, start, target)
    waypoints = [start] + ([mid] if mid is not None else []) + [target]
    gates = [[]] + ([[a for pair in robot.antagonists for a in pair
                      if start[a - 1] > 0 and mid[a - 1] == 0]] if mid is not None else [])
    legs = []
    for (a, b), gate in zip(zip(waypoints, waypoints[1:]), gates):
        poses = _leg(a, b, _ticks_for(a, b, max_step, easing, int(math.ceil(ticks / float(len(gates))))), easing)
        for pose in poses:
            problems = validate(robot, pose)
            if problems:   # cannot happen from a safe start; never send it if it does
                raise ValueError("planned pose is unsafe: " + "; ".join(p.message for p in problems))
        legs.append((poses, gate))
    return legs


def plan_move(robot, start, target, max_step, ticks=1, easing="linear"):
    """The poses of a move from `start` to the safe `target`, one per tick (the legs joined)."""
    return [pose for poses, _ in plan_legs(robot, start, target, max_step, ticks, easing) for pose in poses]


def safe_start(robot, measured):
    """The measured pose made safe to plan from: inside bounds, antagonists and
    linear limits respected (sensor noise can show both of a pair slightly active).

    Only the axes at fault change, towards zero, by as little as the rule needs.
    """
    pose = [min(max(int(v), a.min), a.max) for v, a in zip(measured, robot.axes)]
    for a, b in robot.antagonists:
        if pose[a - 1] > 0 and pose[b - 1] > 0:
            weaker = a if pose[a - 1] <= pose[b - 1] else b
            pose[weaker - 1] = max(0, robot.axis(weaker).min)
    for limit in robot.linear_limits:
        excess = sum(pose[a - 1] for a in limit.axes) - limit.max
        for axis_id in sorted(limit.axes, key=lambda a: -pose[a - 1]):
            if excess <= 0:
                break
            cut = min(excess, pose[axis_id - 1] - robot.axis(axis_id).min)
            pose[axis_id - 1] -= cut
            excess -= cut
    return pose


class MotionPlayer:
    """Plays moves one pose per controller tick; a node calls `tick()` at the
    controller's rate. A new move replaces the one in progress (latest command
    wins) and starts from the last pose sent, or from where the bridge says the
    face is, so the face never jumps and a command stream never starves the
    output. At a hand-over the player waits (`gate`) until `open_gate()`.
    """

    def __init__(self, robot, start, rate, default_duration=0.8, easing="linear"):
        self.robot = robot
        self.rate = float(rate)
        self.default_duration = float(default_duration)
        self.easing = easing
        ease(0.0, easing)
        self.max_step = max_steps_per_tick(robot, self.rate)
        self.current = [int(v) for v in start]   # the last pose sent (or the start)
        self.target = list(self.current)
        self._legs = []                          # [[poses, gate]], the current leg first

    @property
    def moving(self):
        """Steps remain to be played (or the move waits at a gate)."""
        return any(poses for poses, _ in self._legs)

    @property
    def gate(self):
        """The outgoing antagonists the next step waits for (empty when none)."""
        if self._legs and self._legs[0][1]:
            return list(self._legs[0][1])
        return []

    def open_gate(self):
        """The outgoing antagonists measure released: the waiting leg may start."""
        if self._legs:
            self._legs[0][1] = []

    def start(self, target, duration=0.0, start=None):
        """Plan a move to a safe `target`; returns its duration in seconds (gates not counted)."""
        duration = self.default_duration if not duration else float(duration)
        if start is not None:
            self.current = [int(v) for v in start]
        self._legs = [[poses, gate] for poses, gate in plan_legs(
            self.robot, self.current, target, self.max_step, int(round(duration * self.rate)), self.easing)]
        self.target = [int(v) for v in target]
        return sum(len(poses) for poses, _ in self._legs) / self.rate

    def stop(self):
        """Hold the last pose sent."""
        self._legs = []
        self.target = list(self.current)

    def tick(self):
        """The next pose to send, or None when at rest or waiting at a gate."""
        while self._legs and not self._legs[0][0]:
            self._legs.pop(0)
        if not self._legs or self._legs[0][1]:
            return None
        self.current = self._legs[0][0].pop(0)
        if not self._legs[0][0]:
            self._legs.pop(0)
        return self.current
