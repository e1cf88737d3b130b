"""Parameter spaces: between an optimizer's integer vector and a full command.

A space is built from a robot file's `spaces` entry. Each dimension drives
one axis and, in a mirrored space, its right-side partner. Antagonist pairs
are encoded either as one signed dimension (-high..high: negative drives the
second axis), which makes a violation impossible by construction, or as two
dimensions where the weaker of two active antagonists is zeroed.
Linear limits (x1 + x6 <= 300) are met by shrinking the dimensions involved
in proportion. So every vector of the box maps to a command that passes
`safety.validate`, and a feasible vector maps back to itself exactly.
"""

import math
from dataclasses import dataclass
from typing import Tuple

from .safety import validate

ANTAGONIST_ENCODINGS = ("signed", "dominant")


@dataclass(frozen=True)
class Dimension:
    """One dimension of a parameter space: its range and the axes its value sets."""
    name: str                   # "x1", or "x8|x9" for a signed antagonist pair
    low: int
    high: int
    axes: Tuple[int, ...]       # set to the value (to |value| when signed and positive)
    neg_axes: Tuple[int, ...]   # set to -value when a signed value is negative
    label: str                  # human-readable, from the robot's axis names

    @property
    def signed(self):
        """Whether it is a signed antagonist pair (a negative value drives the second axis)."""
        return bool(self.neg_axes)


class ParameterSpace:
    """A robot's named space: the optimizer's integer box and its mapping to and from safe commands."""

    def __init__(self, robot, name="symmetric", antagonists="signed"):
        if name not in robot.spaces:
            raise ValueError("robot %r has no space %r; it has: %s"
                             % (robot.name, name, ", ".join(sorted(robot.spaces)) or "none"))
        if antagonists not in ANTAGONIST_ENCODINGS:
            raise ValueError("antagonists must be one of %s, got %r"
                             % (", ".join(ANTAGONIST_ENCODINGS), antagonists))
        self.robot = robot
        self.name = name
        self.antagonists = antagonists
        spec = robot.spaces[name]
        groups = [self._group(a, spec.mirror) for a in spec.axes]
        self._check_disjoint(groups)
        group_pairs = self._antagonist_groups(groups)
        self.dimensions = self._build_dimensions(groups, group_pairs)
        # Raw-encoded antagonist pairs as (dimension index, dimension index).
        self._dominant_pairs = [] if antagonists == "signed" else [
            (groups.index(g1), groups.index(g2)) for g1, g2 in group_pairs]
        self._check_lows_feasible()

    # ---- construction -------------------------------------------------
    def _group(self, axis_id, mirror):
        partner = self.robot.mirror_of(axis_id) if mirror else None
        return (axis_id,) if partner is None else (axis_id, partner)

    def _check_disjoint(self, groups):
        seen = set()
        for g in groups:
            for a in g:
                if a in seen:
                    raise ValueError("space %r: x%d is driven by two dimensions" % (self.name, a))
                seen.add(a)

    def _antagonist_groups(self, groups):
        """Pairs of dimension groups whose axes are antagonists."""
        where = {a: g for g in groups for a in g}
        pairs = []
        for a, b in self.robot.antagonists:
            ga, gb = where.get(a), where.get(b)
            if ga is None and gb is None:
                continue
            if ga is None or gb is None:
                other = b if ga is not None else a
                if self.robot.axis(other).neutral > 0:
                    raise ValueError("space %r: x%d is optimized but its antagonist x%d rests at %d"
                                     % (self.name, a if ga is not None else b, other,
                                        self.robot.axis(other).neutral))
                continue
            if ga == gb:
                raise ValueError("space %r: antagonists x%d and x%d are in one dimension" % (self.name, a, b))
            if (ga, gb) not in pairs and (gb, ga) not in pairs:
                pairs.append((ga, gb))
        return pairs

    def _label(self, group):
        names = [self.robot.axis(a).name for a in group]
        if len(names) == 2 and names[0][:-2] == names[1][:-2] and names[0][-2:] in ("_L", "_R"):
            return names[0][:-2]
        return "+".join(names)

    def _range(self, group):
        lo = max(self.robot.search_range(a)[0] for a in group)
        hi = min(self.robot.search_range(a)[1] for a in group)
        if lo > hi:
            raise ValueError("space %r: axes %s share no common search range" % (self.name, group))
        return lo, hi

    def _build_dimensions(self, groups, group_pairs):
        signed = {}
        if self.antagonists == "signed":
            for g1, g2 in group_pairs:
                if g1 in signed or g2 in signed:
                    raise ValueError("space %r: signed encoding needs each axis in at most one "
                                     "antagonist pair (x%d)" % (self.name, g1[0]))
                signed[g1] = ("pos", g2)
                signed[g2] = ("neg", g1)
        dims = []
        for g in groups:
            role = signed.get(g)
            if role is None:
                lo, hi = self._range(g)
                dims.append(Dimension("x%d" % g[0], lo, hi, g, (), self._label(g)))
            elif role[0] == "pos":
                neg = role[1]
                (plo, phi), (nlo, nhi) = self._range(g), self._range(neg)
                if plo > 0 or nlo > 0:
                    raise ValueError("space %r: signed pair x%d|x%d needs search ranges from 0"
                                     % (self.name, g[0], neg[0]))
                dims.append(Dimension("x%d|x%d" % (g[0], neg[0]), -nhi, phi, g, neg,
                                      "%s | %s" % (self._label(g), self._label(neg))))
        return dims

    def _check_lows_feasible(self):
        lows = [0 if d.signed else d.low for d in self.dimensions]
        problems = validate(self.robot, self._raw_values(lows))
        if problems:
            raise ValueError("space %r: its lowest point breaks the safety rules: %s"
                             % (self.name, "; ".join(p.message for p in problems)))

    # ---- mapping ------------------------------------------------------
    @property
    def n_dims(self):
        """How many dimensions the space has."""
        return len(self.dimensions)

    @property
    def bounds(self):
        """(low, high) of each dimension."""
        return [(d.low, d.high) for d in self.dimensions]

    def _raw_values(self, params):
        values = list(self.robot.neutral)
        for d, p in zip(self.dimensions, params):
            if d.signed:
                for a in d.axes:
                    values[a - 1] = max(p, 0)
                for a in d.neg_axes:
                    values[a - 1] = max(-p, 0)
            else:
                for a in d.axes:
                    values[a - 1] = p
        return values

    def _check_params(self, params):
        params = list(params)
        if len(params) != self.n_dims:
            raise ValueError("space %r has %d dimensions, got a vector of %d"
                             % (self.name, self.n_dims, len(params)))
        out = []
        for d, p in zip(self.dimensions, params):
            if not math.isfinite(float(p)) or float(p) != round(float(p)):
                raise ValueError("%s: %r is not an integer" % (d.name, p))
            p = int(round(float(p)))
            if not d.low <= p <= d.high:
                raise ValueError("%s: %d is outside %d..%d" % (d.name, p, d.low, d.high))
            out.append(p)
        return out

    def _resolve_antagonists(self, params):
        for i, j in self._dominant_pairs:
            if params[i] > 0 and params[j] > 0:
                if params[i] >= params[j]:
                    params[j] = 0
                else:
                    params[i] = 0

    def _contribution(self, d, p, limit_axes):
        """How many of `limit_axes` dimension d drives at magnitude |p|."""
        active = d.axes if p >= 0 else d.neg_axes
        return sum(1 for a in active if a in limit_axes)

    def _meet_linear_limits(self, params):
        for _ in range(4 * max(1, len(self.robot.linear_limits))):
            broken = False
            for limit in self.robot.linear_limits:
                values = self._raw_values(params)
                excess = sum(values[a - 1] for a in limit.axes) - limit.max
                if excess <= 0:
                    continue
                broken = True
                weights = []
                for i, d in enumerate(self.dimensions):
                    c = self._contribution(d, params[i], limit.axes)
                    floor = 0 if d.signed else max(d.low, 0)
                    room = abs(params[i]) - floor
                    if c and room > 0:
                        weights.append((i, c, room))
                total = sum(c * room for _, c, room in weights)
                if total < excess:
                    raise ValueError("cannot meet %s within the space's bounds" % limit.describe())
                for i, _c, room in weights:
                    cut = min(room, int(math.ceil(excess * room / float(total))))
                    params[i] -= cut if params[i] > 0 else -cut
            if not broken:
                return
        raise ValueError("could not meet the linear limits")  # unreachable for positive sums

    def to_values(self, params):
        """A full, safe command (one value per axis) for an optimizer vector."""
        params = self._check_params(params)
        self._resolve_antagonists(params)
        self._meet_linear_limits(params)
        return self._raw_values(params)

    def repaired(self, params):
        """The vector actually commanded for `params` (after antagonist and limit repair)."""
        return self.from_values(self.to_values(params))

    def from_values(self, values):
        """The vector of a command (reads each dimension's first axis)."""
        values = list(values)
        if len(values) != self.robot.n_axes:
            raise ValueError("expected %d values, got %d" % (self.robot.n_axes, len(values)))
        params = []
        for d in self.dimensions:
            if d.signed:
                pos, neg = values[d.axes[0] - 1], values[d.neg_axes[0] - 1]
                p = pos if pos > 0 else -neg
            else:
                p = values[d.axes[0] - 1]
            params.append(int(min(max(p, d.low), d.high)))
        return params

    def contains(self, values):
        """True when the command is exactly one this space can produce."""
        return self.to_values(self.from_values(values)) == [int(v) for v in values]

    def describe(self):
        """One line per dimension: its name, range and label."""
        return ["%-8s %4d..%-4d %s" % (d.name, d.low, d.high, d.label) for d in self.dimensions]
