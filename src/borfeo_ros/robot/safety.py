"""The safety rules a command must pass before it may reach the robot.

`validate` returns every violation (not just the first) so that an error
message tells the caller everything that is wrong with a command.
"""

import math
import numbers
from dataclasses import dataclass
from typing import Tuple

from .actuator_range import ACTUATOR_MAX, ACTUATOR_MIN


@dataclass(frozen=True)
class Violation:
    """One broken rule: its kind, the axes involved and a message naming both."""
    kind: str               # length | type | range | bounds | antagonist | linear_limit
    axes: Tuple[int, ...]   # 1-based axis ids involved (empty for length)
    message: str


class UnsafeCommand(ValueError):
    """A command broke the robot's safety rules; nothing of it was sent."""

    def __init__(self, violations):
        self.violations = list(violations)
        super().__init__(describe(self.violations))


def describe(violations):
    """The violations' messages as one line."""
    return "; ".join(v.message for v in violations)


def _is_int(v):
    if isinstance(v, bool):
        return False
    if isinstance(v, numbers.Integral):
        return True
    return isinstance(v, numbers.Real) and math.isfinite(v) and float(v).is_integer()


def validate(robot, values):
    """All violations of `values` (one per axis, axis 1 first) for `robot`."""
    values = list(values)
    if len(values) != robot.n_axes:
        return [Violation("length", (), "expected %d values (one per axis), got %d"
                          % (robot.n_axes, len(values)))]
    out = []
    for axis, v in zip(robot.axes, values):
        if not _is_int(v):
            out.append(Violation("type", (axis.id,), "x%d (%s): %r is not an integer"
                                 % (axis.id, axis.name, v)))
        elif not ACTUATOR_MIN <= v <= ACTUATOR_MAX:
            out.append(Violation("range", (axis.id,), "x%d (%s): %s is outside %d..%d"
                                 % (axis.id, axis.name, v, ACTUATOR_MIN, ACTUATOR_MAX)))
        elif not axis.min <= v <= axis.max:
            out.append(Violation("bounds", (axis.id,), "x%d (%s): %s is outside its safe range %d..%d"
                                 % (axis.id, axis.name, v, axis.min, axis.max)))
    if out:
        # Pair and sum rules are meaningless on values that are not actuator values.
        return out
    for a, b in robot.antagonists:
        if values[a - 1] > 0 and values[b - 1] > 0:
            out.append(Violation("antagonist", (a, b),
                                 "x%d=%d and x%d=%d are antagonists and must not both be active"
                                 % (a, values[a - 1], b, values[b - 1])))
    for limit in robot.linear_limits:
        total = sum(values[a - 1] for a in limit.axes)
        if total > limit.max:
            out.append(Violation("linear_limit", limit.axes, "%s broken: %s = %d"
                                 % (limit.describe(),
                                    " + ".join(str(values[a - 1]) for a in limit.axes), total)))
    return out


def require_safe(robot, values):
    """Return the values as ints, or raise UnsafeCommand listing every violation."""
    problems = validate(robot, values)
    if problems:
        raise UnsafeCommand(problems)
    return [int(v) for v in values]
