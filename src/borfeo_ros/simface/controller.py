"""A stand-in for Nikola's own controller: strict command parsing, a plant model of the
pneumatic face (`plant.PneumaticPlant`: lag, dead time, stiction, hysteresis, potentiometers
on their own scale), and fault injection for tests. The simulated face renders
`SimulatedController.positions()`; `feedback()` reports the plant's readings.

Faults, each for a test of what the bridge and the run make of it:

- `drop_fraction`: a fraction of valid commands silently lost;
- `latency` (s): a command reaches the plant this much later;
- `freeze_after` / `frozen`: after N commands (or when set) the controller stops answering
  and the face stands still; commands are ignored;
- `exit_after`: `should_exit` after N commands (the node exits: a crashed controller);
- `feedback_fault`: "garbage" (not JSON) or "short" (one value too few) while the face still
  moves; "echo": the readings are the last command values received while the face stands
  still (a bad controller, or a replay, over a frozen face);
- `restart(seconds, now)`: a fast restart: the face drops to neutral at once, pending
  commands are lost, and the controller is silent (no feedback, commands ignored) for that
  long, then answers again at neutral;
- `glitch(axis_id, value)`: the next single feedback message carries `value` for that axis
  (one in-range outlier), then normal readings;
- `watchdog` (s, 0: off): after that long without a command the controller ramps the face
  to neutral by itself, at most `WATCHDOG_STEP` units a `WATCHDOG_TICK`, and logs it; a
  command stops the ramp. It does not act while the controller is frozen, silent or echoing.
"""

import random

from ..robot import nikola_protocol as proto
from .plant import AxisPlant, PlantSpec, PneumaticPlant

WATCHDOG_STEP = 20       # units a tick: the robot file's speed limit (510 units/s) at 25 Hz
WATCHDOG_TICK = 0.04     # s


def parse_glitch(text, n_axes):
    """"AXIS:VALUE" (e.g. "14:240") -> (axis id, value); ValueError naming the problem."""
    try:
        axis_text, value_text = str(text).split(":")
        axis_id, value = int(axis_text), int(value_text)
    except ValueError:
        raise ValueError("a glitch is AXIS:VALUE, e.g. 14:240; got %r" % (text,)) from None
    if not 1 <= axis_id <= n_axes:
        raise ValueError("glitch %r: axis %d is not one of 1..%d" % (text, axis_id, n_axes))
    if not 0 <= value <= 255:
        raise ValueError("glitch %r: value %d is outside 0..255" % (text, value))
    return axis_id, value


class SimulatedController:
    """Receives rc/command strings; decides what reaches the plant; reports its readings.

    `plant`: a PlantSpec (plant.load_plant, plant.ideal_plant); without one, the ideal
    first-order lag of earlier versions with `tau` and `noise`. `neutral` (default `start`)
    is where a restart and the watchdog take the face. `log(text)` is told what the
    controller does by itself (the watchdog).
    """

    FEEDBACK_FAULTS = ("", "garbage", "short", "echo")

    def __init__(self, n_axes, start, tau=0.08, noise=0.0, seed=0,
                 drop_fraction=0.0, latency=0.0, freeze_after=-1, exit_after=-1,
                 plant=None, neutral=None, watchdog=0.0, log=None):
        self.n_axes = n_axes
        self.neutral = [int(v) for v in (start if neutral is None else neutral)]
        if plant is None:
            plant = PlantSpec(tuple(AxisPlant(tau=float(tau), noise=float(noise), neutral=float(v)) for v in start),
                              name="ideal")
        if len(plant.axes) != n_axes:
            raise ValueError("the plant has %d axes, the controller %d" % (len(plant.axes), n_axes))
        self.plant = PneumaticPlant(plant, start, seed)
        self.drop_fraction = float(drop_fraction)
        self.latency = float(latency)
        self.freeze_after = int(freeze_after)
        self.exit_after = int(exit_after)
        self.watchdog = float(watchdog)
        self._log = log or (lambda text: None)
        self.frozen = False
        self.feedback_fault = ""
        self._garbage_count = 0
        self.received = 0        # valid commands accepted
        self.refused = 0         # malformed commands
        self.dropped = 0
        self.last_values = None
        self._rng = random.Random(seed)
        self._pending = []       # (apply_at, values)
        self._silent_until = None
        self._glitch = None
        self._last_command_at = None
        self._watchdog_next = None    # time of the watchdog's next ramp step while it ramps

    @property
    def silent(self):
        """True while a restart keeps the controller silent."""
        return self._silent_until is not None

    @property
    def _still(self):
        """The face stands still: a frozen controller, or one that echoes its commands."""
        return self.frozen or self.feedback_fault == "echo"

    def handle(self, text, now):
        """Process one rc/command payload: (values or None, error text or None)."""
        if self.frozen or self.silent:
            return None, None
        try:
            values = proto.parse_command(text, self.n_axes)
        except proto.ProtocolError as e:
            self.refused += 1
            return None, str(e)
        if self.drop_fraction > 0 and self._rng.random() < self.drop_fraction:
            self.dropped += 1
            return None, None
        self.received += 1
        self.last_values = values
        self._last_command_at = now
        if self._watchdog_next is not None:
            self._watchdog_next = None
            self._log("watchdog: a command arrived, the ramp to neutral stops")
        self._pending.append((now + self.latency, values))
        if 0 <= self.freeze_after <= self.received:
            self.frozen = True
        return values, None

    @property
    def should_exit(self):
        """Whether the controller has had its `exit_after` commands (the node then exits, as a crashed one)."""
        return 0 <= self.exit_after <= self.received

    def restart(self, seconds, now):
        """A fast restart: neutral at once, pending commands lost, silent for `seconds`."""
        self._pending = []
        self._watchdog_next = None
        self.plant.reset(self.neutral, now)
        self._silent_until = now + float(seconds)
        self._last_command_at = now

    def glitch(self, axis_id, value):
        """The next feedback message reads `value` (0..255) for axis `axis_id` (1-based)."""
        self._glitch = (int(axis_id), int(value))

    def step(self, now, dt=None):
        """Advance to time `now`. `dt` is not used (the plant keeps its own clock); it stays
        for callers of the earlier step(now, dt)."""
        if self._silent_until is not None and now >= self._silent_until:
            self._silent_until = None
            self._last_command_at = now
        if self._last_command_at is None:
            self._last_command_at = now     # the watchdog counts from the first moment seen
        still = self._still or self.silent
        while self._pending and self._pending[0][0] <= now:
            apply_at, values = self._pending.pop(0)
            if still:
                self.plant.hold(apply_at)
            self.plant.set_target(values, apply_at)
        if still:
            self.plant.hold(now)
        else:
            self._watch(now)
            self.plant.step(now)

    def _watch(self, now):
        """The watchdog: with no command for `watchdog` s, ramp the target to neutral."""
        if self.watchdog <= 0 or self._pending:
            return
        if self._watchdog_next is None:
            if now - self._last_command_at < self.watchdog or self.plant.target == self.neutral:
                return
            # From now at the latest: after a freeze its steps are not all due at once.
            self._watchdog_next = max(self._last_command_at + self.watchdog, now)
            self._log("watchdog: no command for %.2f s, ramping the face to neutral" % self.watchdog)
        while self._watchdog_next is not None and self._watchdog_next <= now:
            target = [t + max(-WATCHDOG_STEP, min(WATCHDOG_STEP, n - t))
                      for t, n in zip(self.plant.target, self.neutral)]
            self.plant.set_target(target, self._watchdog_next)
            self._watchdog_next += WATCHDOG_TICK
            if target == self.neutral:
                self._watchdog_next = None
                self._log("watchdog: the face is commanded to neutral")

    def positions(self):
        """The face's pose (what the camera sees)."""
        return self.plant.pose()

    def feedback(self):
        """The rc/return payload to publish, or None when frozen or silent."""
        if self.frozen or self.silent:
            return None
        if self.feedback_fault == "garbage":
            self._garbage_count += 1
            return '{"Message": "PotentioVals", "Vals": ' + "\x00" * (self._garbage_count % 7)
        if self.feedback_fault == "echo":
            values = list(self.last_values if self.last_values is not None else self.plant.target)
        else:
            values = self.plant.readings()
        if self._glitch is not None:
            axis_id, value = self._glitch
            values[axis_id - 1] = value
            self._glitch = None
        if self.feedback_fault == "short":
            values = values[:-1]
        return proto.encode_potentio_vals(values)
