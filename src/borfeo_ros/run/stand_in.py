"""The stand-in robot: a ports.Robot that needs no hardware, for tests and benchmarks.

simface.rig.InProcessRig builds on it (the same robot, filmed and scored in
the process); test/unit/rigs.py and benchmarks/optimizer_overhead.py use it
as it is.
"""

import time

from ..robot.safety import require_safe
from .ports import Arrival, RobotUnavailable


class InstantRobot:
    """Reaches every pose at once, and the pose it was told is its measurement.

    It starts at `neutral`. Given `robot` (a robot file's Robot), every pose is
    checked against its safety rules first, as robot_bridge would. After
    `fail_after` moves it stops answering (RobotUnavailable); each move takes
    `move_time` s. `moves` lists the poses it moved to (move, not start_move).
    """

    def __init__(self, neutral, robot=None, fail_after=None, move_time=0.0):
        self.pose = list(neutral)
        self.robot = robot
        self.fail_after = fail_after
        self.move_time = float(move_time)
        self.moves = []

    def _pose(self, values):
        return require_safe(self.robot, values) if self.robot is not None else list(values)

    def move(self, values):
        """Go to `values` (checked, when there is a robot file); RobotUnavailable after fail_after moves."""
        if self.fail_after is not None and len(self.moves) >= self.fail_after:
            raise RobotUnavailable("controller stopped answering")
        self.pose = self._pose(values)
        self.moves.append(list(self.pose))
        if self.move_time:
            time.sleep(self.move_time)
        return Arrival(time.monotonic(), list(self.pose))

    def start_move(self, values):
        """Go to `values` (checked, when there is a robot file)."""
        self.pose = self._pose(values)

    def wait_idle(self):
        """Already there."""
        return Arrival(time.monotonic(), list(self.pose))

    def verify(self, arrival, after=None):
        """The face is exactly where it was told: the pose is the measurement."""
        return list(self.pose)
