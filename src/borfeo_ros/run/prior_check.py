"""Is this still the face the earlier trials describe? A test of a warm start against the run's own trials.

A face worn or re-assembled since the earlier runs answers a pose otherwise
than they say, and told to the model their trials would steer it wrong. So
after `after` of the run's own trials with a value, each is compared with what
the model of the earlier trials alone predicted there: its standardized
residual z = (observed - mean) / sd, sd the predictive one with the noise,
on the scale the GP is told, by a GP of the earlier trials alone
(ExpressionOptimizer.prior_residuals). On the face
the model describes, sum(z^2) is about chi-square with k degrees of freedom;
beyond its 1 - alpha quantile the face changed, and the run drops the earlier
trials (ExpressionOptimizer.drop_prior) and goes on from its own, as a cold
start would. The test is made once, at the k-th trial.

    z = optimizer.prior_residuals(xs, objectives)
    verdict = face_changed(z)          # PriorVerdict: statistic, p_value, changed
"""

from dataclasses import dataclass
from typing import Callable, List, Optional

import numpy as np
from scipy.stats import chi2

# run.yaml keys: the trial after which the earlier trials were dropped, and the test's figures.
PRIOR_DROPPED = "prior_dropped_at"
PRIOR_CHECK = "prior_check"
# The p-value below which the face changed. Not a false alarm rate to take at its word: the
# first proposals are where the earlier trials predict highest, so they regress below that
# prediction (selection) and z is not N(0, 1) on an unchanged face. In 30 warm runs on the
# unchanged simulated Nikola (benchmarks/self_model_warm_start.py) 2 fell below 0.001 (the
# lowest 2e-4); a strongly worn face gives p < 1e-22 (test_prior_check_face.py).
ALPHA = 1e-5


@dataclass(frozen=True)
class PriorVerdict:
    """The test's figures: k residuals, their sum of squares, its p-value, and the decision."""
    trials: int
    statistic: float
    p_value: float
    alpha: float
    mean_z: float

    @property
    def changed(self) -> bool:
        """True: the run's trials disagree with the earlier ones beyond their uncertainty."""
        return self.p_value < self.alpha

    def record(self) -> dict:
        """For run.yaml's prior_check."""
        return {"trials": self.trials, "chi2": round(self.statistic, 3), "p_value": float("%.3g" % self.p_value),
                "alpha": self.alpha, "mean_z": round(self.mean_z, 3), "changed": self.changed}

    def describe(self) -> str:
        """One line for the log."""
        return ("%d trials of this run against the earlier trials' predictions: chi2 %.1f on %d degrees of "
                "freedom, p = %.2g (mean z %+.2f)" % (self.trials, self.statistic, self.trials, self.p_value,
                                                       self.mean_z))


def face_changed(z, alpha: float = ALPHA) -> PriorVerdict:
    """The chi-square test of standardized residuals `z` (prior_residuals)."""
    z = np.asarray(z, dtype=float)
    if not len(z) or not np.all(np.isfinite(z)):
        raise ValueError("face_changed needs finite residuals, got %r" % (z,))
    stat = float(np.sum(z ** 2))
    return PriorVerdict(len(z), stat, float(chi2.sf(stat, len(z))), float(alpha), float(np.mean(z)))


class PriorWatch:
    """Feeds a run's trials to the test once `after` of them have a value, and drops the
    earlier trials when the face changed: `observe(record)` after each trial (the loop's
    on_trial), `on_verdict(verdict, index)` called once with the trial index of the test."""

    def __init__(self, optimizer, after: int, on_verdict: Callable[[PriorVerdict, int], None],
                 alpha: float = ALPHA):
        self.optimizer, self.after, self.alpha = optimizer, int(after), alpha
        self.on_verdict = on_verdict
        self.xs: List[List[int]] = []
        self.ys: List[float] = []
        self.verdict: Optional[PriorVerdict] = None

    def observe(self, record: dict) -> Optional[PriorVerdict]:
        """Take one trial record; the verdict when this trial completed the test, else None."""
        if self.verdict is not None or record.get("status") != "ok" or not self.optimizer.n_prior:
            return None
        self.xs.append(list(record["params"]))
        self.ys.append(float(record["objective"]))
        if len(self.xs) < self.after:
            return None
        self.verdict = face_changed(self.optimizer.prior_residuals(self.xs, self.ys), self.alpha)
        if self.verdict.changed:
            self.optimizer.drop_prior()
        self.on_verdict(self.verdict, int(record.get("index", len(self.xs) - 1)))
        return self.verdict
