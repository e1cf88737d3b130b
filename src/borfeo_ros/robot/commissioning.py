"""Commissioning: what each actuator of the real face does when commanded.

A pneumatic face's potentiometers read on their own scale (reading = offset +
gain * position), its actuators lag (time constant tau, dead time), stick
(deadband) and depend on the direction they came from (hysteresis), and an axis
can be dead, weak, reversed or coupled to another. `commission` measures each
actuator alone, over an injected port, and returns a `Commissioning`; the file
`save_commissioning` writes is what the bridge loads to measure arrival in
command units, with per-axis tolerances and a settle time.

The port (a ROS one drives the bridge, `simface.commission_port` a simulated
plant in virtual time):

- ``move(values)``: ask for a pose through the safety gate; it ramps there
  within the speed limits (it returns at once);
- ``now()``, ``sleep(seconds)``;
- ``samples(since)``: ``[(t, commanded, readings)]`` since `since`, where
  `commanded` is the pose sent at t (None: none sent then) and `readings` the
  raw readings taken at t (None: none taken then).
"""

import calendar
import math
import os
import textwrap
import time
from dataclasses import asdict, dataclass, field
from typing import Dict, List, Optional, Tuple

import numpy as np
import yaml

from ..files import write_shared_file
from .safety import validate

FORMAT = 1
FLAGS = ("dead", "weak", "reversed", "coupled:xN", "non_monotone")
RERUN = "re-run `rosrun borfeo commission`"


class CommissioningError(ValueError):
    """A commissioning file that cannot be used; the message names the file and the problem."""


# ---------------------------------------------------------------------------
# What was measured
# ---------------------------------------------------------------------------

@dataclass
class StaticMap:
    """The readings held at each command level, up the range and back down (None: not held)."""
    levels: List[int]
    up: List[Optional[float]]
    down: List[Optional[float]]


@dataclass
class StepTrace:
    """The step response the time constants were fitted to (kept for the report, not saved)."""
    t: List[float]             # s from the step's first command: the readings' times
    measured: List[float]      # the raw reading at each t
    model: List[float]         # the fitted model's reading at each t
    command_t: List[float]     # s: when each step was sent (the first at 0)
    command_v: List[float]     # the axis's value in each step
    before: float              # the command before the first step


@dataclass
class AxisCommissioning:
    """What commissioning measured of one axis: how its reading follows the command, its lag,
    deadband, hysteresis and noise, and the flags of what was wrong with it."""
    axis: int
    name: str
    reading_gain: float           # reading = reading_offset + reading_gain * command
    reading_offset: float
    tau: Optional[float]          # s; None when it could not be measured (a dead axis)
    dead_time: Optional[float]    # s
    deadband: float               # command units
    hysteresis: float             # command units: down minus up reading at the same level
    noise: float                  # reading std at rest, command units
    reached: int                  # the largest command level the reading confirmed
    flags: List[str] = field(default_factory=list)
    static_map: Optional[StaticMap] = None
    step: Optional[StepTrace] = None

    def to_command(self, reading):
        """The command a raw reading stands for; NaN for a dead axis (the reading says nothing)."""
        if "dead" in self.flags or self.reading_gain == 0:
            return float("nan")
        return (float(reading) - self.reading_offset) / self.reading_gain

    def arrival_tolerance(self, base):
        """The arrival tolerance (command units): deadband, half the hysteresis and three noise
        stds, or `base` when that is larger."""
        return int(math.ceil(max(float(base), self.deadband + self.hysteresis / 2.0 + 3.0 * self.noise) - 1e-9))


@dataclass
class Commissioning:
    """One robot's commissioning file: the measured axes and the settings and poses that measured them."""
    robot: str
    robot_sha256: str
    date: str                       # ISO 8601, UTC
    source: str                     # how it was made
    axes: Dict[int, AxisCommissioning]
    settings: Dict[str, object] = field(default_factory=dict)
    path: str = ""                  # the file it was loaded from ("" when made in memory)
    poses: List[List[int]] = field(default_factory=list, repr=False)   # every pose the procedure asked for

    def to_command_units(self, readings):
        """Raw readings (one per robot axis) as command units; uncommissioned axes as they are."""
        out = []
        for axis_id, reading in enumerate(readings, 1):
            axis = self.axes.get(axis_id)
            out.append(float(reading) if axis is None else axis.to_command(reading))
        return out

    def settle_time(self):
        """s for the slowest commissioned axis to come within 5% of a step: dead_time + 3 tau."""
        times = [a.dead_time + 3.0 * a.tau for a in self.axes.values()
                 if a.tau is not None and a.dead_time is not None]
        return max(times) if times else 0.0

    def tolerance(self, axis_id, base):
        """The arrival tolerance (command units) for an axis: its deadband, half its
        hysteresis and three noise stds, or `base` when that is larger (or it was not commissioned)."""
        axis = self.axes.get(axis_id)
        return int(math.ceil(base)) if axis is None else axis.arrival_tolerance(base)

    def epoch(self):
        """When it was made, in seconds since the epoch."""
        return calendar.timegm(time.strptime(self.date, "%Y-%m-%dT%H:%M:%SZ"))

    def age_days(self, now_epoch):
        """Its age in days at `now_epoch`."""
        return (float(now_epoch) - self.epoch()) / 86400.0

    def faulty(self):
        """{axis id: flags} of the axes with a flag, in id order."""
        return {i: list(a.flags) for i, a in sorted(self.axes.items()) if a.flags}


FLAG_WORDS = {
    "dead": "dead: its reading did not follow the commands",
    "weak": "weak: it moves less than the other axes, or stops rising before the top of its range",
    "reversed": "reversed: its reading falls as the command rises",
    "non_monotone": "non-monotone: its reading went back while the command went one way",
}


def describe_flag(flag):
    """A flag in words."""
    if flag.startswith("coupled:"):
        return "coupled: moving it moves %s's reading" % flag.split(":", 1)[1]
    return FLAG_WORDS.get(flag, flag)


def _figure(v, fmt):
    return "-" if v is None else fmt % v


def summary_lines(c):
    """The per-axis table and the faulty axes, as lines of text."""
    lines = ["%-4s %-24s %7s %7s %6s %6s %8s %10s %6s %7s  %s"
             % ("axis", "name", "gain", "offset", "tau s", "dead s", "deadband", "hysteresis", "noise", "reached",
                "flags")]
    for i, a in sorted(c.axes.items()):
        lines.append("%-4s %-24s %7.3f %7.1f %6s %6s %8.1f %10.1f %6.2f %7d  %s"
                     % ("x%d" % i, a.name[:24], a.reading_gain, a.reading_offset, _figure(a.tau, "%.3f"),
                        _figure(a.dead_time, "%.3f"), a.deadband, a.hysteresis, a.noise, a.reached,
                        ", ".join(a.flags) or "-"))
    lines.append("settle time %.2f s (the slowest axis: dead time + 3 tau)" % c.settle_time())
    faulty = c.faulty()
    lines.append("faulty axes: " + ("none" if not faulty else "; ".join(
        "x%d (%s) %s" % (i, c.axes[i].name, ", ".join(describe_flag(f) for f in flags))
        for i, flags in faulty.items())))
    return lines


def iso_utc(epoch):
    """`epoch` as an ISO 8601 UTC time, the form commissioning files store."""
    return time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime(epoch))


# ---------------------------------------------------------------------------
# The file
# ---------------------------------------------------------------------------

HEADER = """\
# borfeo commissioning of robot {robot}: how each actuator's potentiometer reads
# and how the actuator moves, measured by borfeo's commission procedure on {date}.
{made}
# Per axis: reading = reading_offset + reading_gain * command (raw units; a reversed
# axis has a negative gain); tau and dead_time (s) of a first-order lag with dead
# time fitted to a step; deadband, hysteresis and noise (reading std at rest) in
# command units; reached: the largest command level the reading confirmed; flags:
# dead, weak, reversed, coupled:xN (moving it moves xN's reading), non_monotone.
# static_map: the raw readings held at each level, going up and coming down.
# The bridge loads it via its ~commissioning parameter. It is valid for the robot
# file whose sha256 is below: {rerun} whenever that file changes.
"""

AXIS_KEYS = ("name", "reading_gain", "reading_offset", "tau", "dead_time", "deadband", "hysteresis", "noise",
             "reached", "flags")


def _rounded(v, digits):
    return None if v is None else round(float(v), digits)


def _axis_dict(a):
    d = {"name": a.name, "reading_gain": _rounded(a.reading_gain, 4), "reading_offset": _rounded(a.reading_offset, 2),
         "tau": _rounded(a.tau, 4), "dead_time": _rounded(a.dead_time, 4), "deadband": _rounded(a.deadband, 2),
         "hysteresis": _rounded(a.hysteresis, 2), "noise": _rounded(a.noise, 3), "reached": int(a.reached),
         "flags": list(a.flags)}
    if a.static_map is not None:
        d["static_map"] = {"levels": [int(v) for v in a.static_map.levels],
                           "up": [_rounded(v, 2) for v in a.static_map.up],
                           "down": [_rounded(v, 2) for v in a.static_map.down]}
    return d


def save_commissioning(path, c):
    """Write `c` to `path` (YAML, with a header saying what it is and how it was made)."""
    data = {"format": FORMAT, "robot": c.robot, "robot_sha256": c.robot_sha256, "date": c.date,
            "source": c.source, "settings": dict(c.settings),
            "axes": {int(i): _axis_dict(a) for i, a in sorted(c.axes.items())}}
    made = "\n".join("# " + line for line in textwrap.wrap("Made with " + c.source, 86))
    text = HEADER.format(robot=c.robot, date=c.date, made=made, rerun=RERUN) + yaml.safe_dump(
        data, sort_keys=False, default_flow_style=None, width=110)
    write_shared_file(path, lambda f: f.write(text))


def _number(value, key, optional=False):
    if value is None and optional:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError("%s: expected a number, got %r" % (key, value))
    return float(value)


def _parse_axis(axis_id, raw, robot):
    key = "axes.%s" % axis_id
    if isinstance(axis_id, bool) or not isinstance(axis_id, int) or not 1 <= axis_id <= robot.n_axes:
        raise ValueError("%s: no such axis on robot %s (axes are 1..%d)" % (key, robot.name, robot.n_axes))
    if not isinstance(raw, dict):
        raise ValueError("%s: expected a mapping" % key)
    missing = [k for k in AXIS_KEYS if k not in raw]
    if missing:
        raise ValueError("%s: missing %s" % (key, ", ".join(missing)))
    flags = raw["flags"]
    if not isinstance(flags, list) or not all(isinstance(f, str) for f in flags):
        raise ValueError("%s.flags: expected a list of strings, got %r" % (key, flags))
    values = {k: _number(raw[k], "%s.%s" % (key, k), optional=k in ("tau", "dead_time"))
              for k in AXIS_KEYS if k not in ("name", "flags")}
    static = None
    if raw.get("static_map") is not None:
        sm = raw["static_map"]
        if not isinstance(sm, dict) or any(not isinstance(sm.get(k), list) for k in ("levels", "up", "down")):
            raise ValueError("%s.static_map: expected {levels: [...], up: [...], down: [...]}" % key)
        static = StaticMap([int(v) for v in sm["levels"]],
                           [_number(v, key + ".static_map.up", True) for v in sm["up"]],
                           [_number(v, key + ".static_map.down", True) for v in sm["down"]])
    if values["reading_gain"] == 0 and "dead" not in flags:
        raise ValueError("%s.reading_gain: 0 on an axis not flagged dead (no inverse)" % key)
    return AxisCommissioning(axis=axis_id, name=str(raw["name"]), reading_gain=values["reading_gain"],
                             reading_offset=values["reading_offset"], tau=values["tau"],
                             dead_time=values["dead_time"], deadband=values["deadband"],
                             hysteresis=values["hysteresis"], noise=values["noise"],
                             reached=int(values["reached"]), flags=list(flags), static_map=static)


def load_commissioning(path, robot):
    """The commissioning in `path`, checked against `robot`; CommissioningError naming the file and problem."""
    def refuse(problem):
        raise CommissioningError("commissioning file %s: %s" % (path, problem))

    if not os.path.isfile(path):
        refuse("no such file (%s to make one)" % RERUN)
    try:
        with open(path) as f:
            data = yaml.safe_load(f)
    except (yaml.YAMLError, UnicodeDecodeError) as e:
        refuse("not valid YAML: %s" % e)
    if not isinstance(data, dict):
        refuse("expected a mapping, got %s" % type(data).__name__)
    missing = [k for k in ("robot", "robot_sha256", "date", "source", "axes") if k not in data]
    if missing:
        refuse("missing %s" % ", ".join(missing))
    if data.get("format", FORMAT) != FORMAT:
        refuse("format %r, this borfeo reads format %d" % (data.get("format"), FORMAT))
    if str(data["robot"]) != robot.name:
        refuse("made for robot %r, not %r" % (data["robot"], robot.name))
    if data["robot_sha256"] != robot.sha256:
        refuse("made for the robot file with sha256 %s, but %s has sha256 %s: the robot file changed since "
               "commissioning: %s" % (data["robot_sha256"], robot.source or "the robot file", robot.sha256, RERUN))
    try:
        iso_epoch = calendar.timegm(time.strptime(str(data["date"]), "%Y-%m-%dT%H:%M:%SZ"))
    except ValueError:
        refuse("date: expected YYYY-MM-DDTHH:MM:SSZ (UTC), got %r" % (data["date"],))
    if not isinstance(data["axes"], dict) or not data["axes"]:
        refuse("axes: expected a mapping of axis id -> its figures")
    try:
        axes = {axis_id: _parse_axis(axis_id, raw, robot) for axis_id, raw in data["axes"].items()}
    except ValueError as e:
        refuse(str(e))
    settings = data.get("settings") or {}
    if not isinstance(settings, dict):
        refuse("settings: expected a mapping")
    return Commissioning(robot=robot.name, robot_sha256=robot.sha256, date=iso_utc(iso_epoch),
                         source=str(data["source"]), axes=dict(sorted(axes.items())), settings=settings,
                         path=os.path.abspath(path))


# ---------------------------------------------------------------------------
# The procedure
# ---------------------------------------------------------------------------

class CommissioningAborted(RuntimeError):
    """The procedure cannot go on (a move that never completes, no readings); the message says why."""


@dataclass(frozen=True)
class CommissionSettings:
    """How the procedure measures: levels, holds, windows and step sizes."""
    levels: int = 5                      # static map levels over the axis's safe range
    deadband_steps: Tuple[int, ...] = (1, 2, 3, 4, 6, 8, 11, 16)   # command offsets tried from rest
    rest: float = 1.0                    # s at neutral before each axis: every reading's baseline
    window: float = 0.4                  # s of readings averaged at the end of each hold
    deadband_window: float = 1.0         # s averaged at each deadband step: a unit's move against the noise
    min_hold: float = 0.5                # s: the shortest settle at a level
    hold_taus: float = 7.0               # a level settles for dead_time + this many taus (within 0.1%)
    steady_max: float = 10.0             # s the step response may take to come steady
    # Asked of each move: below what the speed limits allow, so the bridge stretches it to them.
    move_duration: float = 0.01
    dead_span: float = 0.1               # readings spanning less than this share of the commands: dead
    weak_gain: float = 0.6               # |gain| below this share of the other axes' median: weak
    saturated_slope: float = 0.3         # a top segment rising less than this share of the others: saturated
    coupling_units: float = 5.0          # another axis's reading moving more than these raw units ...
    coupling_noise: float = 5.0          # ... and this many of its noise stds: coupled
    moved_noise: float = 4.0             # a deadband step moved: the held means differ by this many stds


PRELOAD = 0.1       # share of the range a step starts above the bottom, approached from below
QUIET_TICKS = 5      # ticks after a request without a step sent: the face was there already
SENSOR_LIMITS = (0.0, 255.0)


def robust_mean_std(values):
    """Mean and std of readings without their outliers (a reading of a random value): those
    further than 5 robust stds (and 4 units: integer readings can have a MAD of 0) from the median."""
    x = np.asarray(values, dtype=float)
    if x.size == 0:
        return float("nan"), float("nan")
    median = np.median(x)
    x = x[np.abs(x - median) <= max(5.0 * 1.4826 * np.median(np.abs(x - median)), 4.0)]
    return float(x.mean()), float(x.std(ddof=1)) if x.size > 1 else 0.0


def _column_stats(rows):
    """Per axis (columns of `rows`): (means, stds) as robust_mean_std gives them."""
    rows = np.asarray(rows, dtype=float)
    stats = [robust_mean_std(rows[:, j]) for j in range(rows.shape[1])]
    return np.array([m for m, _ in stats]), np.array([s for _, s in stats])


def safe_range(robot, axis_id):
    """(lowest, highest) value of an axis with every other axis at neutral that `validate`
    accepts: its bounds, reduced by the linear limits and antagonists the others' neutral sets."""
    pose = list(robot.neutral)
    axis = robot.axis(axis_id)

    def safe(v):
        pose[axis_id - 1] = v
        return not validate(robot, pose)

    hi = next(v for v in range(axis.max, axis.neutral - 1, -1) if safe(v))
    lo = next(v for v in range(axis.min, axis.neutral + 1) if safe(v))
    return lo, hi


def static_levels(lo, hi, n):
    """The distinct integer levels of `n` evenly spaced from `lo` to `hi`, sorted."""
    return sorted(set(int(round(v)) for v in np.linspace(lo, hi, n)))


def lag_response(command_t, command_v, before, tau, dead_time, at):
    """A first-order lag with dead time, at rest at `before`, driven by the commands
    `command_v` set at `command_t` (each held until the next): its value at times `at`.
    Exact: each change of the command adds its own exponential approach."""
    changes = np.diff(np.concatenate([[before], np.asarray(command_v, dtype=float)]))
    elapsed = np.asarray(at, dtype=float)[:, None] - np.asarray(command_t, dtype=float)[None, :] - dead_time
    if tau > 0:
        share = np.where(elapsed > 0, -np.expm1(-np.maximum(elapsed, 0.0) / tau), 0.0)
    else:
        share = (elapsed >= 0).astype(float)
    return before + share @ changes


def _reading_fit(model, readings, settling):
    """readings ~ offset + gain * model + c * settling, least squares: (offset, gain,
    c * settling, sum of squared residuals)."""
    design = np.column_stack([np.ones_like(model), model, settling])
    normal = design.T @ design
    try:
        coef = np.linalg.solve(normal, design.T @ readings)
    except np.linalg.LinAlgError:
        coef = np.linalg.lstsq(design, readings, rcond=None)[0]
    residual = readings - design @ coef
    return float(coef[0]), float(coef[1]), coef[2] * settling, float(residual @ residual)


def fit_step(command_t, command_v, before, reading_t, reading_v):
    """A first-order lag with dead time fitted (least squares) to a step response.

    `command_t`, `command_v`: the steps sent (the trajectory, a ramp where the speed limits
    make one), `before` the command before them; `reading_t`, `reading_v`: the raw readings.
    Returns (tau, dead_time, offset, gain, model readings at reading_t): a grid over tau
    and dead time, then finer ones around the best. At each point the reading's offset and
    gain are solved exactly, with what is left of an approach to `before` that had not
    ended when the readings start (decaying with the same tau), so a face that is slower
    than the wait before the step still gives its tau.
    """
    reading_t, reading_v = np.asarray(reading_t, dtype=float), np.asarray(reading_v, dtype=float)

    def fit(tau, dead_time):
        y = lag_response(command_t, command_v, before, tau, dead_time, reading_t)
        settling = np.exp(-(reading_t - reading_t[0]) / max(tau, 1e-3))
        return y, _reading_fit(y, reading_v, settling)

    def best(taus, dead_times):
        """(sum of squares, tau, dead_time) of the best pair of the grid."""
        return min((fit(tau, d)[1][3], float(tau), float(d)) for d in dead_times for tau in taus)

    _, tau, dead_time = best(np.geomspace(0.005, 3.0, 40), np.arange(0.0, 0.5, 0.01))
    for spread, step in ((1.18, 0.001), (1.03, 0.0002)):
        _, tau, dead_time = best(tau * np.geomspace(1.0 / spread, spread, 15),
                                 np.arange(max(0.0, dead_time - 12 * step), dead_time + 12.5 * step, step))
    y, (offset, gain, settled, _) = fit(tau, dead_time)
    return tau, dead_time, offset, gain, offset + gain * y + settled


def _outliers(values, noise):
    """Which of a sequence of readings are outliers: far from the median of their 5 neighbours."""
    values = np.asarray(values, dtype=float)
    padded = np.pad(values, 2, mode="reflect")     # the ends' neighbours are inside: an outlier there stands out
    median = np.median(np.lib.stride_tricks.sliding_window_view(padded, 5), axis=1)
    return np.abs(values - median) > max(6.0 * noise, 5.0)


class _Procedure:
    """One commissioning: the port, what it sent, and the measurements of each axis."""

    def __init__(self, port, robot, settings, log):
        self.port, self.robot, self.settings, self.log = port, robot, settings, log
        self.tick = 1.0 / robot.controller.output_rate
        self.last_sent = None
        self.poses = []            # every pose asked for, in order

    # ---- the port ---------------------------------------------------------
    def go(self, pose):
        """Ask for `pose` and wait until its last step is sent."""
        pose = [int(v) for v in pose]
        problems = validate(self.robot, pose)
        if problems:        # the levels are chosen safe: this would be a bug, never sent
            raise CommissioningAborted("refusing to move to an unsafe pose: "
                                       + "; ".join(p.message for p in problems))
        self.poses.append(pose)
        t0 = self.port.now()
        self.port.move(pose, self.settings.move_duration)
        deadline = t0 + self.robot.controller.max_move_duration + 2.0
        while True:
            self.port.sleep(self.tick)
            sent = [list(c) for _, c, _ in self.port.samples(t0) if c is not None]
            if sent:
                self.last_sent = [int(v) for v in sent[-1]]
                if self.last_sent == pose:
                    return
            elif self.port.now() - t0 >= QUIET_TICKS * self.tick and self.last_sent in (None, pose):
                return       # no step needed: the face was commanded there already
            if self.port.now() > deadline:
                raise CommissioningAborted("the move to %s did not complete within %.0f s (last step sent: %s)"
                                           % (_describe(self.robot, pose), deadline - t0,
                                              "none" if not sent else _describe(self.robot, sent[-1])))

    def readings(self, since, until=None):
        rows = [(t, r) for t, _, r in self.port.samples(since)
                if r is not None and (until is None or t <= until)]
        return (np.array([t for t, _ in rows], dtype=float),
                np.array([r for _, r in rows], dtype=float).reshape(len(rows), self.robot.n_axes))

    def hold(self, seconds, window=None):
        """Stay `seconds`; the readings of the last `window` s (default: the settings'), rows of every axis."""
        window = self.settings.window if window is None else window
        self.port.sleep(seconds)
        now = self.port.now()
        _, rows = self.readings(now - window, now)
        if len(rows) == 0:
            raise CommissioningAborted("no readings from the controller in the last %.1f s" % window)
        return rows

    def wait_steady(self, i, start, noise):
        """Wait until axis i's readings stop changing (at least min_hold after `start`)."""
        chunk = max(0.2, self.settings.window / 2.0)
        previous = None
        while True:
            self.port.sleep(chunk)
            now = self.port.now()
            _, rows = self.readings(now - chunk, now)
            mean = robust_mean_std(rows[:, i])[0] if len(rows) else float("nan")
            if previous is not None and now - start >= self.settings.min_hold and \
                    abs(mean - previous) <= max(1.0, 3.0 * noise / math.sqrt(max(1, len(rows)))):
                return
            if now - start > self.settings.steady_max:
                self.log("x%d: readings still changing %.0f s after the step; fitting what was seen"
                         % (i + 1, self.settings.steady_max))
                return
            previous = mean

    # ---- one axis ---------------------------------------------------------
    def axis(self, axis_id):
        s, robot = self.settings, self.robot
        i = axis_id - 1
        axis = robot.axis(axis_id)
        lo, hi = safe_range(robot, axis_id)
        if lo == hi:
            self.log("x%d (%s): no safe range with the other axes at neutral; not commissioned"
                     % (axis_id, axis.name))
            return None
        levels = static_levels(lo, hi, s.levels)

        def pose(v):
            p = list(robot.neutral)
            p[i] = int(v)
            return p

        # Baseline: every reading at rest, for noise and coupling.
        self.go(robot.neutral)
        rest = self.hold(max(s.rest, s.window), max(s.rest, s.window))
        base_mean, base_std = _column_stats(rest)

        # Step response: up the range, as fast as the speed limits allow.
        preload = lo + int(round(PRELOAD * (hi - lo)))
        step, t_ramp = self._step_response(i, pose, lo, preload, hi, base_std[i])
        # Every later hold: long enough for what was measured (a dead axis has nothing to wait for).
        settle = s.min_hold if step is None else max(s.min_hold, step[1] + s.hold_taus * step[0])
        self.port.sleep(max(0.0, t_ramp + settle - self.port.now()))
        held = {("rest", axis.neutral): rest, ("up", hi): self.hold(s.window)}

        # Static map: down the levels from the top, then up again (deadband test on the way).
        for v in levels[-2::-1]:
            self.go(pose(v))
            held[("down", v)] = self.hold(settle + s.window)
        middle = levels[len(levels) // 2]
        trials = []
        for v in levels[1:-1]:
            self.go(pose(v))
            held[("up", v)] = self.hold(settle + s.window)
            if v == middle:
                # Which way the reading goes as the command rises: the top's held reading against the bottom's.
                rising = robust_mean_std(held[("up", hi)][:, i])[0] >= robust_mean_std(held[("down", lo)][:, i])[0]
                trials = self._deadband_trials(i, v, levels, settle, _pooled_std(
                    [rows[:, i] for rows in held.values()], base_std[i]), 1.0 if rising else -1.0)
        result = self._measure(axis, levels, held, step, trials, base_mean, base_std)
        if step is not None and preload < result.reached < hi:
            # The top readings were clipped by the sensor or stopped rising: the step again,
            # to the highest level the readings confirmed, so the whole response is seen.
            again, _ = self._step_response(i, pose, lo, preload, result.reached, base_std[i], settle)
            if again is not None:
                result.tau, result.dead_time, result.step = again
                self.port.sleep(settle)
        self.go(robot.neutral)
        self.hold(settle)
        return result

    def _step_response(self, i, pose, lo, start, top, noise, settle=None):
        """A step from `start` (reached from below, so the backlash is taken up) to `top`:
        ((tau, dead_time, trace) or None when the readings did not follow, end of the ramp).
        The holds before it wait for steady readings when no settle time is known yet."""
        for v in ([lo] if self.last_sent is None or self.last_sent[i] > start else []) + [start]:
            self.go(pose(v))
            if settle is None:
                self.wait_steady(i, self.port.now(), noise)
            else:
                self.port.sleep(settle)
        t_step = self.port.now()
        self.go(pose(top))
        t_ramp = self.port.now()
        self.wait_steady(i, t_ramp, noise)
        return self._step(i, t_step, start, top, noise), t_ramp

    def _step(self, i, t_step, before, target, noise):
        """(tau, dead_time, trace) fitted to the step just made, or None when the readings did not move."""
        samples = self.port.samples(t_step - self.settings.window)
        command_t = [t for t, c, _ in samples if c is not None and t >= t_step]
        command_v = [c[i] for t, c, _ in samples if c is not None and t >= t_step]
        reading_t = np.array([t for t, _, r in samples if r is not None])
        reading_v = np.array([r[i] for _, _, r in samples if r is not None], dtype=float)
        if len(reading_t) < 8 or not command_t:
            return None
        keep = ~_outliers(reading_v, noise)
        reading_t, reading_v = reading_t[keep], reading_v[keep]
        span = abs(robust_mean_std(reading_v[-5:])[0] - robust_mean_std(reading_v[:5])[0])
        if span < self.settings.dead_span * abs(target - before):
            return None
        # A reading at the sensor's limit says only that the position is beyond it.
        inside = (reading_v > SENSOR_LIMITS[0]) & (reading_v < SENSOR_LIMITS[1])
        reading_t, reading_v = reading_t[inside], reading_v[inside]
        tau, dead_time, _, _, model = fit_step(command_t, command_v, before, reading_t, reading_v)
        trace = StepTrace(t=[float(t - t_step) for t in reading_t], measured=[float(v) for v in reading_v],
                          model=[float(v) for v in model], command_t=[float(t - t_step) for t in command_t],
                          command_v=[float(v) for v in command_v], before=float(before))
        return tau, dead_time, trace

    def _deadband_trials(self, i, level, levels, settle, noise, direction):
        """Small steps up from rest at `level` until the reading moves: [(offset, moved)].
        Upwards, the way the level was approached, so the backlash is already taken up
        and only stiction holds the axis; after twice the settle time, as an axis still
        creeping towards its level has no stiction yet. Moved: the held mean went the way
        of the step (`direction`: the sign of the reading's gain) from the rest's by more
        than moved_noise stds of such a difference (and half a unit: the readings are
        integers), `noise` being the readings' std."""
        s = self.settings
        rest = self.hold(settle + s.deadband_window, s.deadband_window)[:, i]
        ref = robust_mean_std(rest)[0]
        top = min(v for v in levels if v > level)
        trials = []
        for offset in s.deadband_steps:
            if level + offset >= top:
                break
            p = list(self.robot.neutral)
            p[i] = level + offset
            self.go(p)
            rows = self.hold(max(0.3, settle) + s.deadband_window, s.deadband_window)[:, i]
            spread = noise * math.sqrt(1.0 / len(rest) + 1.0 / len(rows))
            moved = direction * (robust_mean_std(rows)[0] - ref) > max(0.5, s.moved_noise * spread)
            trials.append((offset, moved))
            if moved:
                break
        return trials

    def _measure(self, axis, levels, held, step, deadband_trials, base_mean, base_std):
        s, i = self.settings, axis.id - 1
        means = {k: _column_stats(rows) for k, rows in held.items()}
        up = [means[("up", v)][0][i] if ("up", v) in means else None for v in levels]
        down = [means[("down", v)][0][i] if ("down", v) in means else None for v in levels]
        clipped = {k for k, (m, _) in means.items()
                   if not SENSOR_LIMITS[0] + 1.5 <= m[i] <= SENSOR_LIMITS[1] - 1.5}
        flags = []
        points = [(v, way, m[i]) for (way, v), (m, _) in sorted(means.items(), key=lambda kv: kv[0][1])
                  if way != "rest" and (way, v) not in clipped]
        readings = [r for _, _, r in points]
        command_span = levels[-1] - levels[0]
        dead = not readings or max(readings) - min(readings) < s.dead_span * command_span
        # Each sweep from end to end: the bottom is held only coming down, the top only going up.
        ends = {levels[0]: ("down", down[0]), levels[-1]: ("up", up[-1])}
        rising = [(v, r) for v, (way, r) in ((v, ends.get(v, ("up", up[k]))) for k, v in enumerate(levels))
                  if r is not None and (way, v) not in clipped]
        falling = [(v, r) for v, (way, r) in ((v, ends.get(v, ("down", down[k]))) for k, v in enumerate(levels))
                   if r is not None and (way, v) not in clipped]
        # Do the readings still rise at the top of the range?
        knee = _saturation_knee(rising, s.saturated_slope) if not dead else None
        fit_points = [(v, way, r) for v, way, r in points if knee is None or v <= knee]
        offset, gain = _static_fit(fit_points)
        noise_raw = _pooled_std([rows[:, i] for k, rows in held.items() if k not in clipped], base_std[i])
        if dead:
            flags.append("dead")
            return AxisCommissioning(axis.id, axis.name, gain, offset, None, None, 0.0, 0.0, noise_raw,
                                     axis.neutral, flags, StaticMap(levels, up, down), None)
        if knee is not None:
            flags.append("weak")
        if gain < 0:
            flags.append("reversed")
        moved_others = self._coupled(i, means, base_mean, base_std)
        flags += ["coupled:x%d" % (j + 1) for j in moved_others]
        if not (_monotone(rising, gain, max(2.0, s.moved_noise * noise_raw))
                and _monotone(falling, gain, max(2.0, s.moved_noise * noise_raw))):
            flags.append("non_monotone")
        both = [(u, d) for u, d in zip(up, down) if u is not None and d is not None]
        hysteresis = float(np.mean([(d - u) / gain for u, d in both])) if both else 0.0
        deadband = _deadband(deadband_trials)
        reached = max(v for v, _ in rising if knee is None or v <= knee) if rising else axis.neutral
        tau, dead_time, trace = step if step is not None else (None, None, None)
        return AxisCommissioning(axis.id, axis.name, gain, offset, tau, dead_time, deadband, max(0.0, hysteresis),
                                 noise_raw / abs(gain), int(reached), flags, StaticMap(levels, up, down), trace)

    def _coupled(self, i, means, base_mean, base_std):
        """The other axes whose readings moved while this one was held at its levels."""
        s = self.settings
        moved = np.max([np.abs(m - base_mean) for m, _ in means.values()], axis=0)
        limit = np.maximum(s.coupling_units, s.coupling_noise * base_std)
        return [j for j in np.flatnonzero(moved > limit) if j != i]


def _pooled_std(windows, otherwise):
    """The readings' std pooled over held windows (their variances, weighted by their
    degrees of freedom: one window has a few readings only); `otherwise` when there are none."""
    pairs = [(len(w) - 1, robust_mean_std(w)[1] ** 2) for w in windows if len(w) > 1]
    dof = sum(d for d, _ in pairs)
    return float(math.sqrt(sum(d * v for d, v in pairs) / dof)) if dof else float(otherwise)


def _static_fit(points):
    """(offset, gain) of reading = offset + gain * command from [(command, "up"|"down", reading)].

    The direction is a third term (half the hysteresis, down minus up): the bottom level
    is held only coming down and the top only going up, which would tilt a plain line.
    """
    commands = [v for v, _, _ in points]
    if len(set(commands)) < 2:
        return (points[0][2] if points else 0.0), 0.0
    design = np.column_stack([np.ones(len(points)), commands, [1.0 if way == "down" else -1.0 for _, way, _ in points]])
    coef = np.linalg.lstsq(design, np.array([r for _, _, r in points]), rcond=None)[0]
    return float(coef[0]), float(coef[1])


def _saturation_knee(rising, share):
    """The level above which the up sweep's readings stop rising (None when they do not):
    its top segments' slopes below `share` of the median slope of those under them."""
    if len(rising) < 3:
        return None
    slopes = [(r1 - r0) / float(v1 - v0) for (v0, r0), (v1, r1) in zip(rising, rising[1:])]
    knee = None
    for k in range(len(slopes) - 1, 0, -1):
        below = np.median(slopes[:k])
        if below == 0 or slopes[k] / below >= share:
            break
        knee = rising[k][0]
    return knee


def _monotone(rising, gain, tolerance):
    readings = [r * math.copysign(1.0, gain) for _, r in rising]
    return all(b - a >= -tolerance for a, b in zip(readings, readings[1:]))


def _deadband(trials):
    """Command units the axis stuck through: midway between the last offset that did not
    move the reading and the first that did (the largest tried, a lower bound, when none did)."""
    previous = 0
    for offset, moved in trials:
        if moved:
            return (previous + offset) / 2.0
        previous = offset
    return float(previous)


def _describe(robot, pose):
    changed = ["x%d=%d" % (a.id, v) for a, v in zip(robot.axes, pose) if v != a.neutral]
    return "neutral" if not changed else "neutral with " + ", ".join(changed)


def _flag_weak(axes, share):
    """Flag the axes whose |gain| is below `share` of the median of the other live axes."""
    live = {i: abs(a.reading_gain) for i, a in axes.items() if "dead" not in a.flags}
    for i, gain in live.items():
        others = [g for j, g in live.items() if j != i]
        if others and gain < share * float(np.median(others)) and "weak" not in axes[i].flags:
            axes[i].flags.insert(0, "weak")


def commission(port, robot, axes, log=print, settings=None, source=""):
    """Measure each actuator of `axes` alone (the others at neutral) over `port`; a Commissioning.

    Per axis: a step from neutral to the top of its safe range (tau and dead time fitted
    to the trajectory the port recorded), a static map down and up its range (gain and
    offset, hysteresis, noise, saturation), small steps from rest (deadband), and what
    the other axes' readings did meanwhile (coupling). The face ends at neutral.
    """
    settings = settings or CommissionSettings()
    unknown = [a for a in axes if not 1 <= int(a) <= robot.n_axes]
    if unknown:
        raise ValueError("no such axis on robot %s: %s (axes are 1..%d)"
                         % (robot.name, ", ".join(str(a) for a in unknown), robot.n_axes))
    procedure = _Procedure(port, robot, settings, log)
    measured = {}
    try:
        for n, axis_id in enumerate(axes, 1):
            log("x%d (%s): measuring, axis %d of %d" % (axis_id, robot.axis(axis_id).name, n, len(axes)))
            result = procedure.axis(int(axis_id))
            if result is not None:
                measured[int(axis_id)] = result
    except BaseException:
        try:
            procedure.go(robot.neutral)
        except Exception as e:        # the port itself failed: say so, keep the first error
            log("could not return the face to neutral: %s" % e)
        raise
    _flag_weak(measured, settings.weak_gain)
    settings_dict = {k: (list(v) if isinstance(v, tuple) else v) for k, v in asdict(settings).items()}
    return Commissioning(robot=robot.name, robot_sha256=robot.sha256 or "", date=iso_utc(time.time()),
                         source=source, axes=measured, settings=settings_dict, poses=procedure.poses)
