"""A plant model of a pneumatic face: what the actuators and their potentiometers do
with the commands they get (docs/simface.md, "The plant model").

Per axis (`AxisPlant`), in the order a command goes through them:

- `dead_time` (s): the command reaches the muscle this much later (valve and tube);
- `strength`: a weak axis reaches only neutral + strength * (target - neutral);
- supply drift (`PlantSpec.drift_amplitude`, `drift_period`): the travel from the axis
  minimum scales by 1 + a * sin(2 pi t / period), the same for every axis;
- `leak` (units/s): while a command is held, the drive sags towards the axis minimum;
  a new value for the axis restores it;
- `hysteresis` (units): the rest position lags behind the drive by half of it against
  the direction of travel;
- `deadband` (units, stiction): an axis at rest does not move until the drive is more
  than this away from it; then it slips all the way;
- `tau` (s): it moves as a first-order lag (0: at once); `stuck`: it does not move;
- the potentiometer reads offset + gain * position (255 - position when `reversed`) +
  normal noise of std `noise`, rounded and clipped to 0..255; a fraction `outlier_rate`
  of the readings are a random value in 0..255 instead; `sensor_stuck`: the reading stays
  at its first value.

The state advances in substeps of at most 5 ms with the exact first-order decay of each,
so a step of any length gives the same face. No ROS here: sim_nikola wraps it.
"""

import math
import os
from dataclasses import dataclass, fields, replace
from typing import Tuple

import numpy as np
import yaml

from ..robot.actuator_range import ACTUATOR_MAX, ACTUATOR_MIN

SUBSTEP = 0.005      # s: fine against the fastest tau (0.08) and dead time (0.03) in use
AT_REST = 0.05       # units: a slipping axis this close to its drive comes to rest (stiction holds it again)


class PlantFileError(ValueError):
    """The plant file is malformed; the message names the key and problem."""


@dataclass(frozen=True)
class AxisPlant:
    """One actuator and its potentiometer (see the module docstring)."""
    tau: float = 0.08
    dead_time: float = 0.0
    deadband: float = 0.0
    hysteresis: float = 0.0
    gain: float = 1.0
    offset: float = 0.0
    noise: float = 0.0
    outlier_rate: float = 0.0
    strength: float = 1.0
    stuck: bool = False
    sensor_stuck: bool = False
    reversed: bool = False
    leak: float = 0.0
    # From the robot file, not the plant file: where a weak axis and a leak lead.
    neutral: float = 0.0
    minimum: float = ACTUATOR_MIN
    maximum: float = ACTUATOR_MAX


ROBOT_FIELDS = ("neutral", "minimum", "maximum")
FLAGS = ("stuck", "sensor_stuck", "reversed")
# Plant-file key -> (lowest, highest, whether the lowest itself is allowed).
RANGES = {
    "tau": (0.0, math.inf, True),
    "dead_time": (0.0, 2.0, True),
    "deadband": (0.0, 255.0, True),
    "hysteresis": (0.0, 255.0, True),
    "gain": (0.0, math.inf, False),
    "offset": (-255.0, 255.0, True),
    "noise": (0.0, 255.0, True),
    "outlier_rate": (0.0, 1.0, True),
    "strength": (0.0, 1.0, True),
    "leak": (0.0, 255.0, True),
}
AXIS_KEYS = tuple(f.name for f in fields(AxisPlant) if f.name not in ROBOT_FIELDS)
TOP_KEYS = ("description", "default", "axes", "drift")
DRIFT_KEYS = ("amplitude", "period")


@dataclass(frozen=True)
class PlantSpec:
    """The whole face: one AxisPlant per robot axis (in id order) and the supply drift."""
    axes: Tuple[AxisPlant, ...]
    drift_amplitude: float = 0.0
    drift_period: float = 90.0
    name: str = ""
    source: str = ""

    def describe(self):
        """One line for a log: the name, the file, the faults it holds."""
        faults = ["x%d %s" % (i, k) for i, a in enumerate(self.axes, 1) for k in FLAGS if getattr(a, k)]
        faults += ["x%d strength %g" % (i, a.strength) for i, a in enumerate(self.axes, 1) if a.strength != 1.0]
        faults += ["x%d leak %g/s" % (i, a.leak) for i, a in enumerate(self.axes, 1) if a.leak > 0]
        return "%s (%s)%s" % (self.name or "unnamed", self.source or "built in",
                              ": " + ", ".join(faults) if faults else "")


def _robot_axes(robot, base):
    return tuple(replace(base, neutral=float(a.neutral), minimum=float(a.min), maximum=float(a.max))
                 for a in robot.axes)


def ideal_plant(robot, tau=0.08, noise=1.0):
    """The ideal actuator of earlier versions: a first-order lag, readings in command units."""
    return PlantSpec(_robot_axes(robot, AxisPlant(tau=float(tau), noise=float(noise))), name="ideal")


# ---- the plant file --------------------------------------------------------------------
def _fail(key, problem):
    raise PlantFileError("plant file: %s: %s" % (key, problem))


def _mapping(raw, key, known):
    if not isinstance(raw, dict):
        _fail(key or "<top>", "expected a mapping")
    for k in raw:
        if k not in known:
            _fail("%s.%s" % (key, k) if key else str(k), "unknown key (known: %s)" % ", ".join(known))
    return raw


def _number(value, key, low, high, low_allowed=True):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or math.isnan(value):
        _fail(key, "expected a number, got %r" % (value,))
    if value > high or value < low or (value == low and not low_allowed):
        _fail(key, "expected %s %g%s, got %r" % (">=" if low_allowed else ">", low,
                                                   "" if high == math.inf else " and <= %g" % high, value))
    return float(value)


def _axis_values(raw, key):
    """The AxisPlant fields a plant-file entry sets, checked."""
    out = {}
    for k, v in _mapping(raw, key, AXIS_KEYS).items():
        if k in FLAGS:
            if not isinstance(v, bool):
                _fail("%s.%s" % (key, k), "expected true or false, got %r" % (v,))
            out[k] = v
        else:
            out[k] = _number(v, "%s.%s" % (key, k), *RANGES[k])
    return out


def plant_from_dict(data, robot, name="", source=""):
    """Build and check a PlantSpec for `robot` from a parsed plant file."""
    if data is None:
        data = {}
    _mapping(data, "", TOP_KEYS)
    base = AxisPlant(**_axis_values(data.get("default", {}), "default"))
    axes = list(_robot_axes(robot, base))
    overrides = data.get("axes") or {}
    if not isinstance(overrides, dict):
        _fail("axes", "expected a mapping of axis id -> settings")
    for axis_id, raw in overrides.items():
        key = "axes.%s" % (axis_id,)
        if isinstance(axis_id, bool) or not isinstance(axis_id, int) or not 1 <= axis_id <= len(axes):
            _fail(key, "unknown axis %r (axes are 1..%d)" % (axis_id, len(axes)))
        axes[axis_id - 1] = replace(axes[axis_id - 1], **_axis_values(raw, key))
    drift = _mapping(data.get("drift") or {}, "drift", DRIFT_KEYS)
    amplitude = _number(drift.get("amplitude", 0.0), "drift.amplitude", 0.0, 0.5)
    period = _number(drift.get("period", 90.0), "drift.period", 0.0, math.inf, low_allowed=False)
    return PlantSpec(tuple(axes), amplitude, period, name, source)


def load_plant(path, robot):
    """Load and check a plant file (docs/simface.md) for `robot`."""
    if not os.path.isfile(path):
        raise PlantFileError("plant file: %s: no such file" % path)
    with open(path, encoding="utf-8") as f:
        try:
            data = yaml.safe_load(f)
        except yaml.YAMLError as e:
            raise PlantFileError("plant file: %s: not valid YAML: %s" % (path, e)) from None
    name = os.path.splitext(os.path.basename(path))[0]
    return plant_from_dict(data, robot, name=name, source=os.path.abspath(path))


# ---- the plant -------------------------------------------------------------------------
class PneumaticPlant:
    """The state of a face under `spec`: `set_target` the commands, `step` the time on,
    read `pose()` (what the face shows) and `readings()` (what its potentiometers say).
    Deterministic for a seed."""

    def __init__(self, spec, start, seed=0):
        self.spec = spec
        n = len(spec.axes)
        if len(start) != n:
            raise ValueError("the start pose has %d values for %d axes" % (len(start), n))

        def column(name):
            return np.array([getattr(a, name) for a in spec.axes], dtype=float)

        self._tau, self._dead_time, self._deadband = column("tau"), column("dead_time"), column("deadband")
        self._dead_times = sorted(set(self._dead_time.tolist()))
        self._half_play = column("hysteresis") / 2.0
        self._gain, self._offset, self._noise = column("gain"), column("offset"), column("noise")
        self._outlier_rate, self._strength, self._leak = column("outlier_rate"), column("strength"), column("leak")
        self._neutral, self._minimum, self._maximum = column("neutral"), column("minimum"), column("maximum")
        self._stuck = column("stuck").astype(bool)
        self._sensor_stuck = column("sensor_stuck").astype(bool)
        self._reversed = column("reversed").astype(bool)
        self._noise_rng = np.random.default_rng(seed)
        self._outlier_rng = np.random.default_rng([seed, 1])   # outliers leave the noise stream as it was
        self._stuck_reading = None
        self.reset(start, None)

    def reset(self, pose, now):
        """The face at `pose` at once, at rest, commanded there (a controller that restarted)."""
        self.position = np.asarray(pose, dtype=float).copy()
        self._target = [int(v) for v in pose]
        self._time = now
        self._commands = [(-math.inf, self.position.copy())]   # (time set, values), oldest first
        self._command = self.position.copy()                    # what reaches the muscles now
        self._play = self.position.copy()                       # the rest position hysteresis leaves
        self._sag = np.zeros_like(self.position)
        self._slipping = np.zeros(self.position.shape, dtype=bool)

    @property
    def target(self):
        """The last values set (a list of ints)."""
        return list(self._target)

    def set_target(self, values, now):
        """Command `values` at time `now` (they reach each muscle after its dead time)."""
        values = np.asarray(values, dtype=float)
        if values.shape != self.position.shape:
            raise ValueError("a target has %d values for %d axes" % (values.size, self.position.size))
        self.step(now)
        self._target = [int(v) for v in values]
        self._commands.append((self._time, values.copy()))

    def hold(self, now):
        """The clock moves to `now` and the face stands still (a frozen controller)."""
        if self._time is None or now > self._time:
            self._time = now

    def step(self, now):
        """Advance the face to time `now` (an earlier time changes nothing)."""
        if self._time is None:
            self._time = now
            return
        while self._time < now:
            # A command reaching a muscle starts a new stretch: its dead time is kept exactly.
            end = min([now] + [a for a in self._arrivals() if a > self._time])
            n = max(1, int(math.ceil((end - self._time) / SUBSTEP - 1e-9)))
            h = (end - self._time) / n
            for k in range(n):
                self._substep(self._time + k * h, h)
            self._time = end

    def _arrivals(self):
        return [set_at + d for set_at, _ in self._commands[1:] for d in self._dead_times]

    def _command_at(self, t):
        """What reaches each muscle at time t: its latest command at least its dead time old."""
        due = [i for i, (set_at, _) in enumerate(self._commands) if set_at + self._dead_time.max() <= t]
        if due[-1] > 0:
            del self._commands[:due[-1]]    # every muscle has the newest of these: the rest are spent
        command = self._commands[0][1].copy()
        for set_at, values in self._commands[1:]:
            arrived = set_at + self._dead_time <= t
            command[arrived] = values[arrived]
        return command

    def _substep(self, t, h):
        """Advance h seconds from time t, under the commands that have arrived by t."""
        command = self._command_at(t)
        self._sag[command != self._command] = 0.0      # a new value refills the muscle
        self._command = command
        drive = self._neutral + self._strength * (command - self._neutral)
        if self.spec.drift_amplitude:
            supply = 1.0 + self.spec.drift_amplitude * math.sin(2.0 * math.pi * t / self.spec.drift_period)
            drive = self._minimum + (drive - self._minimum) * supply
        drive = np.clip(drive, self._minimum, self._maximum)
        self._sag = np.minimum(self._sag + self._leak * h, drive - self._minimum)
        drive = drive - self._sag
        # Backlash: the rest position moves only when the drive pulls it beyond half the play.
        self._play = np.clip(np.clip(self._play, drive - self._half_play, drive + self._half_play),
                             self._minimum, self._maximum)
        gap = self._play - self.position
        self._slipping |= np.abs(gap) > self._deadband
        moving = self._slipping & ~self._stuck
        lagged = self._tau > 0
        alpha = np.where(lagged, 1.0 - np.exp(-h / np.where(lagged, self._tau, 1.0)), 1.0)
        self.position[moving] += alpha[moving] * gap[moving]
        self._slipping &= np.abs(self._play - self.position) >= AT_REST

    def pose(self):
        """The face's pose as integers (what the camera sees)."""
        return [int(v) for v in np.clip(np.rint(self.position), ACTUATOR_MIN, ACTUATOR_MAX)]

    def readings(self):
        """The potentiometers now, as integers 0..255: one fresh noise and outlier draw a call."""
        travel = np.where(self._reversed, ACTUATOR_MAX - self.position, self.position)
        reading = self._offset + self._gain * travel
        if self._noise.any():
            reading = reading + self._noise_rng.normal(0.0, self._noise)
        if self._outlier_rate.any():
            hit = self._outlier_rng.random(reading.shape) < self._outlier_rate
            reading = np.where(hit, self._outlier_rng.integers(ACTUATOR_MIN, ACTUATOR_MAX + 1, reading.shape),
                               reading)
        reading = np.clip(np.rint(reading), ACTUATOR_MIN, ACTUATOR_MAX)
        if self._stuck_reading is None:
            self._stuck_reading = reading.copy()
        reading = np.where(self._sensor_stuck, self._stuck_reading, reading)
        return [int(v) for v in reading]
