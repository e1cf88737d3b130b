"""A face robot described by data: axes, mirrors, antagonists, limits.

The robot file (YAML) is the only place that knows a robot; loading checks
it and fails with a message naming the key and the problem.
"""

import hashlib
import os
from dataclasses import dataclass
from typing import Dict, List, Optional, Tuple

import yaml

from .actuator_range import ACTUATOR_MAX, ACTUATOR_MIN
from .safety import validate

SIDES = ("L", "R", "C")


class RobotFileError(ValueError):
    """The robot file is malformed; the message names the key and problem."""


@dataclass(frozen=True)
class Axis:
    """One axis of a robot file: its action unit, side, neutral and safe range."""
    id: int
    name: str
    au: Optional[str]
    side: str
    neutral: int
    min: int
    max: int
    au_below_neutral: Optional[str] = None


@dataclass(frozen=True)
class LinearLimit:
    """A cap on the sum of some axes' values."""
    axes: Tuple[int, ...]
    max: int

    def describe(self):
        """The limit as it reads in messages: "x1 + x6 <= 300"."""
        return "%s <= %d" % (" + ".join("x%d" % a for a in self.axes), self.max)


@dataclass(frozen=True)
class SpaceSpec:
    """A parameter space a robot file names: the axes it drives and whether it mirrors them."""
    name: str
    axes: Tuple[int, ...]
    mirror: bool
    description: str = ""


PROTOCOLS = ("nikola_json", "actuator_command", "uint8_multi_array")
EASINGS = ("linear", "smooth")


@dataclass(frozen=True)
class ControllerSpec:
    """How robot_bridge talks to the robot's own controller, and what it may trust."""
    # Feedback: the controller reports measured positions on return_topic. Without it a
    # move counts as arrived when its last step is sent (open loop), stated in run.yaml.
    # No default: a robot file says which it is (a silent open loop checks nothing).
    feedback: bool
    protocol: str = "nikola_json"
    command_topic: str = "rc/command"
    return_topic: str = ""
    output_rate: float = 25.0         # Hz: steps sent to the controller while moving
    move_duration: float = 0.8        # s, when a command asks for 0
    max_move_duration: float = 30.0   # s: a longer request is refused
    easing: str = "linear"
    feedback_timeout: float = 0.5     # s without feedback: stale
    arrival_timeout: float = 2.0      # s after the last step for the measured pose to arrive
    # Antagonist hand-over: the outgoing actuator must measure <= handover_threshold (units)
    # before the incoming one starts, so a pair never pulls against itself; a hand-over
    # waiting longer than handover_timeout (s) is a fault.
    handover_threshold: int = 10
    handover_timeout: float = 2.0


@dataclass
class RobotModel:
    """A loaded robot file: axes, pair and sum rules, speed limits, spaces and how to talk to it."""
    name: str
    axes: List[Axis]
    mirrors: List[Tuple[int, int]]
    antagonists: List[Tuple[int, int]]
    linear_limits: List[LinearLimit]
    fixed: Tuple[int, ...]
    speed_limits: Dict[int, float]          # every axis: units per second
    spaces: Dict[str, SpaceSpec]
    search_bounds: Dict[int, Tuple[int, int]]
    controller: ControllerSpec
    # Every axis: how far (units) a measured position may be from its target and count as there.
    arrival_tolerance: Dict[int, int]
    description: str = ""
    source: Optional[str] = None
    sha256: Optional[str] = None
    expression_file: Optional[str] = None   # the robot's named poses (absolute path)
    # The axes that move the whole head (None: the file does not say).
    head_axes: Optional[Tuple[int, ...]] = None

    @property
    def n_axes(self):
        """How many axes the robot has."""
        return len(self.axes)

    @property
    def head_fixed(self):
        """The head stays where it is during a run: the robot file names its
        head axes and all are fixed (a head without axes counts too). A file
        that does not say is not assumed to have a still head."""
        return self.head_axes is not None and set(self.head_axes) <= set(self.fixed)

    def axis(self, axis_id):
        """The axis with the 1-based id `axis_id`."""
        return self.axes[axis_id - 1]

    @property
    def neutral(self):
        """The neutral pose, one value per axis."""
        return [a.neutral for a in self.axes]

    def mirror_of(self, axis_id):
        """The right-side partner of a left axis (None when it has none)."""
        for left, right in self.mirrors:
            if left == axis_id:
                return right
        return None

    def search_range(self, axis_id):
        """Bounds the optimizer searches within (inside the safe range)."""
        axis = self.axis(axis_id)
        return self.search_bounds.get(axis_id, (axis.min, axis.max))


def _fail(key, problem):
    raise RobotFileError("robot file: %s: %s" % (key, problem))


def _int(value, key):
    if isinstance(value, bool) or not isinstance(value, int):
        _fail(key, "expected an integer, got %r" % (value,))
    return value


def _axis_ref(value, key, ids):
    _int(value, key)
    if value not in ids:
        _fail(key, "unknown axis %r (axes are 1..%d)" % (value, len(ids)))
    return value


def _pairs(raw, key, ids):
    if not isinstance(raw, list):
        _fail(key, "expected a list of [axis, axis] pairs")
    pairs = []
    for i, pair in enumerate(raw):
        k = "%s[%d]" % (key, i)
        if not isinstance(pair, (list, tuple)) or len(pair) != 2:
            _fail(k, "expected a pair [axis, axis], got %r" % (pair,))
        a, b = (_axis_ref(v, k, ids) for v in pair)
        if a == b:
            _fail(k, "an axis cannot pair with itself (x%d)" % a)
        pairs.append((a, b))
    return pairs


def _parse_axes(raw):
    if not isinstance(raw, list) or not raw:
        _fail("axes", "expected a non-empty list of axes")
    axes, names = [], set()
    for i, entry in enumerate(raw):
        key = "axes[%d]" % i
        if not isinstance(entry, dict):
            _fail(key, "expected a mapping")
        for required in ("id", "name", "neutral"):
            if required not in entry:
                _fail(key, "missing key %r" % required)
        axis_id = _int(entry["id"], key + ".id")
        if axis_id != i + 1:
            _fail(key + ".id", "ids must be 1..N in order (a command is positional); "
                  "expected %d, got %d (duplicate or missing id?)" % (i + 1, axis_id))
        name = str(entry["name"])
        if name in names:
            _fail(key + ".name", "duplicate axis name %r" % name)
        names.add(name)
        lo = _int(entry.get("min", ACTUATOR_MIN), key + ".min")
        hi = _int(entry.get("max", ACTUATOR_MAX), key + ".max")
        if not ACTUATOR_MIN <= lo <= hi <= ACTUATOR_MAX:
            _fail(key, "need %d <= min <= max <= %d, got min=%d max=%d"
                  % (ACTUATOR_MIN, ACTUATOR_MAX, lo, hi))
        neutral = _int(entry["neutral"], key + ".neutral")
        if not lo <= neutral <= hi:
            _fail(key + ".neutral", "neutral %d is outside its bounds %d..%d" % (neutral, lo, hi))
        side = entry.get("side", "C")
        if side not in SIDES:
            _fail(key + ".side", "expected one of %s, got %r" % ("/".join(SIDES), side))
        axes.append(Axis(axis_id, name, entry.get("au"), side, neutral, lo, hi,
                         entry.get("au_below_neutral")))
    return axes


def _per_axis(raw, key, ids, convert):
    """{axis: value} for every axis from `N` or `{default: N, axis: N, ...}`."""
    if not isinstance(raw, dict):
        raw = {"default": raw}
    if "default" not in raw:
        _fail(key, "needs a default for the axes it does not name: {default: N, axis: N, ...}")
    out = dict.fromkeys(ids, convert(raw["default"], key + ".default"))
    for a, v in raw.items():
        if a != "default":
            out[_axis_ref(a, key, ids)] = convert(v, "%s.%s" % (key, a))
    return out


def _non_negative_int(value, key):
    if _int(value, key) < 0:
        _fail(key, "expected >= 0, got %d" % value)
    return value


def _positive(value, key):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0 < value < float("inf"):
        _fail(key, "expected a positive number, got %r" % (value,))
    return float(value)


# What to write when a required key is missing: a lab's first robot file should
# not have to guess what the bridge checks.
_CONTROLLER_EXAMPLE = ("controller: {feedback: true, return_topic: rc/return, protocol: nikola_json, "
                      "command_topic: rc/command} (arrival measured from the readings), or, for "
                      "open loop, controller: {feedback: false, protocol: nikola_json, "
                      "command_topic: rc/command} (a move counts as arrived when its last step is sent)")


def _parse_controller(raw):
    if raw is None:
        _fail("controller", "missing: how robot_bridge talks to the robot's controller; write "
              + _CONTROLLER_EXAMPLE)
    if not isinstance(raw, dict):
        _fail("controller", "expected a mapping")
    known = ControllerSpec.__dataclass_fields__
    for k in raw:
        if k not in known:
            _fail("controller.%s" % k, "unknown key (known: %s)" % ", ".join(known))
    if "feedback" not in raw:
        _fail("controller.feedback", "missing: write feedback: true (the controller reports positions on "
              "return_topic; arrival is measured) or feedback: false (open loop: no arrival check)")
    spec = ControllerSpec(**raw)
    if spec.protocol not in PROTOCOLS:
        _fail("controller.protocol", "expected one of %s, got %r" % (", ".join(PROTOCOLS), spec.protocol))
    if spec.easing not in EASINGS:
        _fail("controller.easing", "expected one of %s, got %r" % (", ".join(EASINGS), spec.easing))
    if not isinstance(spec.feedback, bool):
        _fail("controller.feedback", "expected true or false")
    if spec.feedback and not spec.return_topic:
        _fail("controller.return_topic", "feedback: true needs the topic the controller reports positions on")
    for name in ("output_rate", "move_duration", "max_move_duration", "feedback_timeout", "arrival_timeout"):
        _positive(getattr(spec, name), "controller." + name)
    if spec.move_duration > spec.max_move_duration:
        _fail("controller.move_duration", "longer than max_move_duration")
    _non_negative_int(spec.handover_threshold, "controller.handover_threshold")
    _positive(spec.handover_timeout, "controller.handover_timeout")
    return spec


def _parse_spaces(raw, ids, fixed):
    spaces = {}
    if not isinstance(raw, dict):
        _fail("spaces", "expected a mapping of space name -> {axes, mirror}")
    for name, spec in raw.items():
        key = "spaces.%s" % name
        if not isinstance(spec, dict) or "axes" not in spec:
            _fail(key, "expected a mapping with 'axes'")
        axes = tuple(_axis_ref(a, key + ".axes", ids) for a in spec["axes"])
        if len(set(axes)) != len(axes):
            _fail(key + ".axes", "an axis is listed twice")
        for a in axes:
            if a in fixed:
                _fail(key + ".axes", "x%d is fixed and cannot be optimized" % a)
        spaces[name] = SpaceSpec(name, axes, bool(spec.get("mirror", False)),
                                 str(spec.get("description", "")))
    return spaces


def robot_from_dict(data, source=None, sha256=None):
    """Build and check a RobotModel from parsed YAML."""
    if not isinstance(data, dict):
        _fail("<top>", "expected a mapping")
    if "name" not in data:
        _fail("name", "missing")
    axes = _parse_axes(data.get("axes"))
    ids = set(a.id for a in axes)

    mirrors = _pairs(data.get("mirrors", []), "mirrors", ids)
    seen = set()
    for i, (left, right) in enumerate(mirrors):
        for a in (left, right):
            if a in seen:
                _fail("mirrors[%d]" % i, "x%d is in more than one mirror pair" % a)
            seen.add(a)
        la, ra = axes[left - 1], axes[right - 1]
        if (la.neutral, la.min, la.max) != (ra.neutral, ra.min, ra.max):
            _fail("mirrors[%d]" % i, "x%d and x%d must share neutral and bounds to mirror" % (left, right))

    antagonists = _pairs(data.get("antagonists", []), "antagonists", ids)

    limits = []
    for i, raw in enumerate(data.get("linear_limits", []) or []):
        key = "linear_limits[%d]" % i
        if not isinstance(raw, dict) or "axes" not in raw or "max" not in raw:
            _fail(key, "expected {axes: [...], max: N}")
        limit_axes = tuple(_axis_ref(a, key + ".axes", ids) for a in raw["axes"])
        limits.append(LinearLimit(limit_axes, _int(raw["max"], key + ".max")))

    fixed = tuple(_axis_ref(a, "fixed", ids) for a in data.get("fixed", []) or [])
    head_axes = None
    if "head_axes" in data:
        if not isinstance(data["head_axes"], (list, tuple)):
            _fail("head_axes", "expected a list of axes (empty: the head cannot move)")
        head_axes = tuple(_axis_ref(a, "head_axes", ids) for a in data["head_axes"])

    # Required: a move is never faster than this, whatever duration a caller asks for.
    if data.get("speed_limits") is None:
        _fail("speed_limits", "missing: units per second each axis may move, {default: N, axis: N, ...}")
    speed_limits = _per_axis(data["speed_limits"], "speed_limits", ids, _positive)
    # Required too: a default would set how close counts as arrived without the lab knowing.
    if data.get("arrival_tolerance") is None:
        _fail("arrival_tolerance", "missing: units a measured position may be from its target and count as "
              "arrived, {default: N, axis: N, ...} (Nikola: arrival_tolerance: {default: 10}, 4% of the "
              "range); an open-loop robot writes one too, for when it gets feedback")
    tolerance = _per_axis(data["arrival_tolerance"], "arrival_tolerance", ids, _non_negative_int)

    search_bounds = {}
    for a, bounds in (data.get("search_bounds") or {}).items():
        key = "search_bounds.%s" % a
        _axis_ref(a, key, ids)
        if not isinstance(bounds, (list, tuple)) or len(bounds) != 2:
            _fail(key, "expected [low, high]")
        lo, hi = (_int(b, key) for b in bounds)
        axis = axes[a - 1]
        if not axis.min <= lo <= hi <= axis.max:
            _fail(key, "[%d, %d] is not inside the axis range %d..%d" % (lo, hi, axis.min, axis.max))
        search_bounds[a] = (lo, hi)

    spaces = _parse_spaces(data.get("spaces", {}) or {}, ids, fixed)

    robot = RobotModel(
        name=str(data["name"]), axes=axes, mirrors=mirrors, antagonists=antagonists,
        linear_limits=limits, fixed=fixed, speed_limits=speed_limits, spaces=spaces,
        search_bounds=search_bounds, controller=_parse_controller(data.get("controller")),
        arrival_tolerance=tolerance, head_axes=head_axes,
        description=str(data.get("description", "")), source=source, sha256=sha256)

    # The neutral pose is where the face rests and returns to: it must be safe.
    problems = validate(robot, robot.neutral)
    if problems:
        _fail("axes[*].neutral", "the neutral pose breaks the safety rules: "
              + "; ".join(p.message for p in problems))
    return robot


def load_robot(path):
    """Load and check a robot file."""
    if not os.path.isfile(path):
        raise RobotFileError("robot file: %s: no such file" % path)
    with open(path, "rb") as f:
        raw = f.read()
    try:
        data = yaml.safe_load(raw)
    except yaml.YAMLError as e:
        raise RobotFileError("robot file: %s: not valid YAML: %s" % (path, e)) from None
    robot = robot_from_dict(data, source=os.path.abspath(path), sha256=hashlib.sha256(raw).hexdigest())
    if data.get("expressions"):
        robot.expression_file = os.path.join(os.path.dirname(os.path.abspath(path)), str(data["expressions"]))
        if not os.path.isfile(robot.expression_file):
            raise RobotFileError("robot file: expressions: no such file %s" % robot.expression_file)
    return robot


def package_dir():
    """The borfeo package root (holds config/), from this file's location.

    Works from the source tree and from a catkin devel space, where the
    package's Python is a symlinked or __init__-forwarded copy of src/.
    """
    here = os.path.dirname(os.path.realpath(__file__))   # src/borfeo_ros/robot
    root = os.path.normpath(os.path.join(here, os.pardir, os.pardir, os.pardir))
    if os.path.isdir(os.path.join(root, "config")):
        return root
    env = os.environ.get("BORFEO_PACKAGE_DIR")
    if env:
        return env
    raise RuntimeError("cannot find the borfeo package directory; set BORFEO_PACKAGE_DIR")


def default_robot_file():
    """The path of Nikola's robot file, the default."""
    return os.path.join(package_dir(), "config", "nikola.yaml")
