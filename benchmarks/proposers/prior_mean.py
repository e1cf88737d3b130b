"""The self-model as the GP's prior mean, instead of telling the earlier trials.

The launch's warm start tells every earlier trial to the run's GP (prior_runs,
ExpressionOptimizer.warm_start): its fit then costs the cube of all of them at
every trial. This variant tells the run's GP only the run's own trials, and
takes the self-model (run/self_model.py, fitted once on the earlier trials'
seven scores) as its prior mean: the GP models the residual between what a trial
gave and what the self-model predicted there, m(x) = the objective of the
self-model's median scores at x, on the warped scale the GP is told. Where the
run has no trial nearby, the GP's mean is m(x); near its trials the residuals
correct it. Everything else (the warp, the seeds, the exploiting steps, the
Thompson draws, skopt's search, the hold of the kernel) is the launch's.

    prior = self_model_prior(model, optimizer_warp, "fear")
    opt = PriorMeanOptimizer(space, prior, n_initial=0, n_seeds=1, **launch_options)

Measured in benchmarks/self_model_warm_start.py (docs/benchmarks.md).
"""

import numpy as np

from borfeo_ros.run.objective import objective_value
from borfeo_ros.run.optimizer import ExpressionOptimizer

# Forward-difference step of the prior's gradient, in skopt's normalized [0, 1] space.
GRAD_STEP = 1e-4


def self_model_prior(model, warp, emotion, kind="target", vector=None):
    """m: normalized poses (n, d) -> minus the warped objective of `model`'s median scores there
    (what the GP is told of a trial: skopt minimizes); `warp` the optimizer's ObjectiveWarp,
    `emotion`, `kind` and `vector` the run's objective (objective.objective_value)."""
    def prior(X):
        scores = model.warp.inverse(model.predict_latent(np.atleast_2d(X), normalized=True))
        return -np.array([warp(objective_value(s, emotion, kind, vector=vector)) for s in scores])
    return prior


def with_prior_mean(estimator, prior):
    """A copy of the GP `estimator` (skopt's, or the MAP one) that fits y - prior(X) and
    predicts prior(X) + its mean (the mean's gradient too, for skopt's L-BFGS search).
    The prior is a class attribute, so the clones skopt makes at every fit keep it."""
    base = type(estimator)

    class PriorMeanGP(base):
        def fit(self, X, y):
            X = np.asarray(X, dtype=float)
            return super().fit(X, np.asarray(y, dtype=float) - self.prior(X))

        def predict(self, X, return_std=False, return_cov=False, return_mean_grad=False, return_std_grad=False):
            X = np.atleast_2d(np.asarray(X, dtype=float))
            out = super().predict(X, return_std=return_std, return_cov=return_cov,
                                  return_mean_grad=return_mean_grad, return_std_grad=return_std_grad)
            if not isinstance(out, tuple):
                return out + self.prior(X)
            out = list(out)
            out[0] = out[0] + self.prior(X)
            if return_mean_grad:
                # skopt returns (mean, [std,] mean_grad[, std_grad]) for one point
                steps = X[0] + np.vstack([np.zeros(X.shape[1]), GRAD_STEP * np.eye(X.shape[1])])
                m = self.prior(steps)
                out[2 if (return_std or return_cov) else 1] = out[2 if (return_std or return_cov) else 1] + \
                    (m[1:] - m[0]) / GRAD_STEP
            return tuple(out)

    PriorMeanGP.prior = staticmethod(prior)
    PriorMeanGP.__name__ = PriorMeanGP.__qualname__ = "PriorMean" + base.__name__
    return PriorMeanGP(**estimator.get_params(deep=False))


class PriorMeanOptimizer(ExpressionOptimizer):
    """ExpressionOptimizer whose GP (the MAP one, then skopt's) has `prior` as its mean
    (self_model_prior); told only the run's own trials."""

    def __init__(self, space, prior, **options):
        super().__init__(space, **options)
        self.prior = prior
        self._opt.base_estimator_ = with_prior_mean(self._opt.base_estimator_, prior)

    def _skopt_gp(self):
        return with_prior_mean(super()._skopt_gp(), self.prior)
