"""The scale on which the GP models the objective: its logit, by default.

Every objective borfeo maximizes is a bounded score: a probability, a mean
rating on 0..1, a margin on -1..1 (``objective.objective_range``). Early in a
run nearly every pose scores near the bottom of that range: a face that does
not yet show the target emotion scores 0.00-0.05. A GP of the raw score then
sees a flat floor with one bump, often the prototype, and climbs that bump.
On the logit scale 0.001 and 0.05 lie 4 apart, so the model learns which way
the score rises before any pose scores well, and the top of the range is
stretched too, where two good basins differ by a few hundredths. Output
warping of this kind is what HEBO does with its power transforms (Cowen-Rivers
et al., JAIR 2022); docs/benchmarks.md has the measurement.

Only what the model is told changes: trial logs, reports and the best keep
the objective itself, and the posterior mean is handed back in its units.
"""

from __future__ import annotations

import math

import numpy as np

WARPS = ("none", "logit")
# How close to the range's ends a score is taken at face value: a score of
# 0.0001 is told as 0.001. Measured: 1e-4 follows frame noise among faces
# that all score ~0, 1e-2 flattens the floor again (docs/benchmarks.md).
DEFAULT_EPS = 1e-3


class ObjectiveWarp:
    """``warp(y)``: what the GP is told for objective y; ``inverse(z)``: back.

    ``kind`` none: y itself. ``kind`` logit: y mapped from [low, high] to
    [0, 1], clipped to [eps, 1 - eps] and passed through log(p / (1 - p)).
    """

    def __init__(self, kind="none", low=0.0, high=1.0, eps=DEFAULT_EPS):
        if kind not in WARPS:
            raise ValueError("objective_warp must be one of %s, got %r" % (", ".join(WARPS), kind))
        low, high, eps = float(low), float(high), float(eps)
        if not (math.isfinite(low) and math.isfinite(high) and low < high):
            raise ValueError("the objective's range must be finite with low < high, got [%r, %r]" % (low, high))
        if not 0.0 < eps < 0.5:
            raise ValueError("the warp's eps must be in (0, 0.5), got %r" % (eps,))
        self.kind, self.low, self.high, self.eps = kind, low, high, eps

    def __call__(self, y):
        """The latent value the GP is told for objective `y`."""
        y = float(y)
        if self.kind == "none":
            return y
        p = min(max((y - self.low) / (self.high - self.low), self.eps), 1.0 - self.eps)
        return math.log(p / (1.0 - p))

    def inverse(self, z):
        """Objective units of a latent value (or an array of them)."""
        z = np.asarray(z, dtype=float)
        if self.kind == "none":
            return z if z.ndim else float(z)
        y = self.low + (self.high - self.low) / (1.0 + np.exp(-z))
        return y if y.ndim else float(y)

    def __repr__(self):
        if self.kind == "none":
            return "ObjectiveWarp('none')"
        return "ObjectiveWarp(%r, %r, %r, eps=%r)" % (self.kind, self.low, self.high, self.eps)
