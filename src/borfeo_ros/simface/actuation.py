"""Actuator values -> FACS action-unit intensities, per side of the face.

Each axis of the robot file drives its `au` when raised above its neutral
value and its `au_below_neutral` (if any) when lowered below it (upper lids:
up closes the eye, AU43; down opens it wide, AU5). The travel away from
neutral, as a fraction of the way to the axis limit, goes through a
pneumatic-like response -- nothing below a dead zone (the valve must
overcome the skin's pre-tension), a smooth rise, saturation before the end
(the silicone skin stiffens) -- then a per-axis gain from the face file:

    a = gain * response(travel),   response(u) = smooth((u - dz) / (sat - dz))

The face file may add couplings: an axis also driving another AU (a jaw drop
parts the lips, AU25). Several drives of one AU on one side combine as
1 - prod(1 - a), which stays in 0..1. Side-L axes act on the face's left,
side-R on its right, side-C on both.

Intensities are 0..1 = OpenFace intensity / 5 (what calibration fits).
"""

from collections import OrderedDict

import numpy as np

from ..robot.safety import validate

SIDES = ("L", "R")


def response_curve(u, dead_zone, saturation, softness=1.0):
    """Normalised travel 0..1 -> response 0..1 (vectorised)."""
    span = max(float(saturation) - float(dead_zone), 1e-6)
    t = np.clip((np.asarray(u, dtype=np.float64) - dead_zone) / span, 0.0, 1.0)
    smooth = t * t * (3.0 - 2.0 * t)
    return (1.0 - softness) * t + softness * smooth


class Term:
    """One axis driving one AU in one direction."""
    __slots__ = ("index", "axis_id", "direction", "au", "gain", "sides")

    def __init__(self, index, axis_id, direction, au, gain, sides):
        self.index, self.axis_id, self.direction = index, axis_id, direction
        self.au, self.gain, self.sides = au, float(gain), sides

    def __repr__(self):
        return "Term(x%d %s %s gain=%.3f %s)" % (self.axis_id, "up" if self.direction > 0 else "down",
                                                 self.au, self.gain, "".join(self.sides))


def check_values(robot, values):
    """The values as a float array, or ValueError naming what is wrong.

    Only the form is checked (length, integers, 0..255 and the axis range):
    the simulated face also shows poses the safety gate would not send.
    """
    if isinstance(values, np.ndarray):
        values = values.tolist()
    try:
        values = list(values)
    except TypeError:
        raise ValueError("actuator values must be a sequence of %d integers, got %r"
                         % (robot.n_axes, type(values).__name__)) from None
    problems = [p for p in validate(robot, values) if p.kind in ("length", "type", "range", "bounds")]
    if problems:
        raise ValueError("invalid actuator vector: " + "; ".join(p.message for p in problems))
    return np.asarray(values, dtype=np.float64)


class ActuationModel:
    """Robot file + the face file's `actuation` section -> AU intensities."""

    def __init__(self, robot, cfg=None):
        cfg = dict(cfg or {})
        self.robot = robot
        resp = dict(cfg.get("response") or {})
        self.dead_zone = float(resp.get("dead_zone", 0.05))
        self.saturation = float(resp.get("saturation", 0.95))
        self.softness = float(resp.get("softness", 1.0))
        if not 0.0 <= self.dead_zone < self.saturation <= 1.0:
            raise ValueError("actuation.response: need 0 <= dead_zone < saturation <= 1, got %s..%s"
                             % (self.dead_zone, self.saturation))
        self.default_gain = float(cfg.get("default_gain", 0.5))
        gains = {int(k): dict(v or {}) for k, v in (cfg.get("gains") or {}).items()}
        for axis_id in gains:
            if not 1 <= axis_id <= robot.n_axes:
                raise ValueError("actuation.gains: unknown axis %d (robot %s has 1..%d)"
                                 % (axis_id, robot.name, robot.n_axes))
        self.terms = []
        n = robot.n_axes
        self.neutral = np.array([a.neutral for a in robot.axes], dtype=np.float64)
        self.up_span = np.array([max(a.max - a.neutral, 1) for a in robot.axes], dtype=np.float64)
        self.down_span = np.array([max(a.neutral - a.min, 1) for a in robot.axes], dtype=np.float64)
        for i, axis in enumerate(robot.axes):
            listed = gains.get(axis.id, {})
            sides = SIDES if axis.side == "C" else (axis.side,)
            if axis.au:
                self.terms.append(Term(i, axis.id, +1, axis.au, listed.get(axis.au, self.default_gain), sides))
            if axis.au_below_neutral:
                self.terms.append(Term(i, axis.id, -1, axis.au_below_neutral,
                                       listed.get(axis.au_below_neutral, self.default_gain), sides))
            for au, g in listed.items():
                if au not in (axis.au, axis.au_below_neutral):   # a coupling, driven upwards
                    self.terms.append(Term(i, axis.id, +1, str(au), g, sides))
        self.aus = list(OrderedDict.fromkeys(t.au for t in self.terms))
        assert n == len(self.neutral)

    def wear_out(self, amount, seed=0):
        """Wear the face: every term's gain times a factor drawn uniformly from
        [1 - amount, 1 + amount / 2] (seeded), as a worn or re-assembled face answers
        the same actuator values otherwise. Returns the factors."""
        if not 0.0 <= float(amount) < 1.0:
            raise ValueError("wear amount must be in [0, 1), got %r" % (amount,))
        rng = np.random.default_rng(seed)
        factors = rng.uniform(1.0 - amount, 1.0 + amount / 2.0, size=len(self.terms))
        for t, k in zip(self.terms, factors):
            t.gain *= float(k)
        return factors

    def travel(self, values):
        """(up, down) normalised travel away from neutral, each 0..1 (arrays)."""
        v = np.asarray(values, dtype=np.float64)
        up = np.clip((v - self.neutral) / self.up_span, 0.0, 1.0)
        down = np.clip((self.neutral - v) / self.down_span, 0.0, 1.0)
        return up, down

    def term_activations(self, values, gains=None, dead_zone=None, saturation=None):
        """(..., n_terms) activations gain * response for values (..., n_axes)."""
        up, down = self.travel(values)
        idx = np.array([t.index for t in self.terms], dtype=int)
        direction = np.array([t.direction for t in self.terms])
        u = np.where(direction > 0, up[..., idx], down[..., idx])
        r = response_curve(u, self.dead_zone if dead_zone is None else dead_zone,
                           self.saturation if saturation is None else saturation, self.softness)
        g = np.array([t.gain for t in self.terms]) if gains is None else np.asarray(gains)
        return np.clip(g * r, 0.0, 1.0)

    def combine(self, activations, side):
        """(..., n_terms) activations -> (..., n_aus) intensities on one side."""
        keep = np.ones(activations.shape[:-1] + (len(self.aus),))
        for j, t in enumerate(self.terms):
            if side in t.sides:
                k = self.aus.index(t.au)
                keep[..., k] = keep[..., k] * (1.0 - activations[..., j])
        return 1.0 - keep

    def action_units(self, values, checked=False):
        """{"L": {AU: 0..1}, "R": {...}} for one actuator vector."""
        v = values if checked else check_values(self.robot, values)
        act = self.term_activations(v)
        out = {}
        for side in SIDES:
            a = self.combine(act, side)
            out[side] = {au: float(a[k]) for k, au in enumerate(self.aus)}
        return out
