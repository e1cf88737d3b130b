"""The commissioning port over a simulated plant, in virtual time.

`robot.commissioning.commission` drives a port; this one is a `PneumaticPlant`
behind the bridge's own motion: a move is checked with `safety.require_safe` and
played by `motion.MotionPlayer` one step per controller tick (the robot file's
output_rate, within its speed limits), as robot_bridge plays it. The clock is
simulated: `sleep` advances the plant, so a whole face is commissioned in seconds.
"""

import bisect

from ..robot.motion import MotionPlayer
from ..robot.safety import require_safe
from .plant import PneumaticPlant

FEEDBACK_RATE = 20.0     # Hz: readings per second, as sim_nikola publishes them


class PlantPort:
    """A commissioning port on a simulated pneumatic face, its time simulated."""

    def __init__(self, robot, spec, seed=0, feedback_rate=FEEDBACK_RATE, start=None):
        start = list(robot.neutral if start is None else start)
        controller = robot.controller
        self.robot = robot
        self.plant = PneumaticPlant(spec, start, seed=seed)
        self.player = MotionPlayer(robot, start, controller.output_rate, controller.move_duration, controller.easing)
        self.tick_period = 1.0 / controller.output_rate
        self.read_period = 1.0 / float(feedback_rate)
        self.time = 0.0
        self._ticks = self._reads = 0          # counters, so the periods never drift
        self._times, self._log = [], []        # the samples, in time order
        self.plant.step(0.0)

    def now(self):
        """The simulated time (s)."""
        return self.time

    def move(self, values, duration=0.0):
        """Start a move to `values` (refused whole if unsafe); its steps go out as time passes."""
        self.player.start(require_safe(self.robot, values), duration)

    def _record(self, t, commanded, readings):
        self._times.append(t)
        self._log.append((t, commanded, readings))

    def sleep(self, seconds):
        """Advance the simulated time by `seconds`: the move's steps and the readings due meanwhile."""
        end = self.time + max(0.0, float(seconds))
        while True:
            tick_at, read_at = self._ticks * self.tick_period, self._reads * self.read_period
            if min(tick_at, read_at) > end:
                break
            if tick_at <= read_at:
                self._ticks += 1
                pose = self.player.tick()
                if pose is not None:
                    self.plant.set_target(pose, tick_at)
                    self._record(tick_at, list(pose), None)
            else:
                self._reads += 1
                self.plant.step(read_at)
                self._record(read_at, None, self.plant.readings())
        self.plant.step(end)
        self.time = end

    def samples(self, since):
        """[(t, commanded or None, readings or None)] from `since` on."""
        return self._log[bisect.bisect_left(self._times, since):]

    def commanded(self):
        """Every step sent to the plant, in order."""
        return [c for _, c, _ in self._log if c is not None]
