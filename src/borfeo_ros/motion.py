"""Smooth moves between poses, in steps, that stay safe on the way.

Between two safe poses, bounds and linear limits hold on any interpolated
pose (they are convex; intermediate values are floored so sums never grow),
but antagonists do not: going from x8 active to x9 active would pass through
both active. So an incoming antagonist is held at zero until the outgoing
one has reached zero.
"""

import math

from .safety import validate

EASINGS = ("linear", "smooth")


def ease(t, easing):
    if easing == "linear":
        return t
    if easing == "smooth":      # smoothstep: zero speed at both ends
        return t * t * (3.0 - 2.0 * t)
    raise ValueError("easing must be one of %s, got %r" % (", ".join(EASINGS), easing))


def plan_move(robot, start, target, steps, easing="linear"):
    """The poses of a move, `steps` of them, the last one being `target`."""
    if steps < 1:
        raise ValueError("a move needs at least one step")
    ease(0.0, easing)   # reject an unknown easing before planning
    start, target = [int(v) for v in start], [int(v) for v in target]
    poses = []
    for k in range(1, steps + 1):
        s = ease(k / float(steps), easing)
        pose = [int(math.floor(a + (b - a) * s + 1e-9)) for a, b in zip(start, target)]
        if k == steps:
            pose = list(target)
        for a, b in robot.antagonists:
            i, j = a - 1, b - 1
            if pose[i] > 0 and pose[j] > 0:
                # Hold back whichever is rising towards its target.
                if target[i] > start[i]:
                    pose[i] = 0
                else:
                    pose[j] = 0
        poses.append(pose)
    for pose in poses:
        problems = validate(robot, pose)
        if problems:   # cannot happen for safe endpoints; never send it if it does
            raise ValueError("planned pose is unsafe: " + "; ".join(p.message for p in problems))
    return poses


class MotionPlayer:
    """Time-driven execution of moves: a node calls `poll(now)` from a timer.

    A new command during a move starts from the last pose sent, so the face
    never jumps.
    """

    def __init__(self, robot, start, default_duration=0.8, steps=20, easing="linear"):
        self.robot = robot
        self.default_duration = float(default_duration)
        self.steps = int(steps)
        self.easing = easing
        ease(0.0, easing)
        self.current = [int(v) for v in start]
        self.target = list(self.current)
        self._poses = []
        self._times = []

    @property
    def moving(self):
        return bool(self._poses)

    def start(self, target, duration, now):
        """Plan a move to a safe `target`; `duration` 0 means the default."""
        duration = self.default_duration if not duration or duration <= 0 else float(duration)
        poses = plan_move(self.robot, self.current, target, self.steps, self.easing)
        dt = duration / len(poses)
        self._poses = poses
        self._times = [now + dt * (k + 1) for k in range(len(poses))]
        self.target = list(poses[-1])
        return duration

    def poll(self, now):
        """The pose to send now, or None. Skips steps that are overdue."""
        due = None
        while self._times and self._times[0] <= now + 1e-9:
            self._times.pop(0)
            due = self._poses.pop(0)
        if due is not None:
            self.current = due
        return due
