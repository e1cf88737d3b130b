"""The self-model of the earlier trials as the GP's prior mean (warm_start:=prior_mean).

Told to the run's GP, the earlier trials make every fit cost the cube of all of
them, and a GP that has them fits the run's own few trials as small
corrections of a confident model. With a prior mean the GP is told only the
run's own trials and models the residual between what a trial gave and what
the self-model (self_model.py, fitted once on the earlier trials' seven
scores) predicted there: m(x) = the objective of the self-model's median
scores at x, on the warped, negated scale the GP is told. Where the run has no
trial nearby the GP's mean is m(x); near its trials the residuals correct it.

    m = self_model_prior(model, optimizer.warp, "fear")
    gp = with_prior_mean(gp, m)          # fits y - m(X), predicts m(X) + its mean
"""

import numpy as np

from .objective import objective_value

# Forward-difference step of the prior's gradient, in skopt's normalized [0, 1] space.
GRAD_STEP = 1e-4


def self_model_prior(model, warp, emotion, kind="target", vector=None, human_model=None):
    """m: normalized poses (n, d) -> minus the warped objective of `model`'s median scores there
    (what the GP is told of a trial: skopt minimizes); `warp` the optimizer's ObjectiveWarp,
    `emotion`, `kind`, `vector` and `human_model` the run's objective (objective.objective_value)."""
    def prior(X):
        scores = model.warp.inverse(model.predict_latent(np.atleast_2d(X), normalized=True))
        return -np.array([warp(objective_value(s, emotion, kind, human_model, vector)) for s in scores])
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
            if not return_mean_grad:
                out[0] = out[0] + self.prior(X)
                return tuple(out)
            # skopt asks the mean's gradient for one point: (mean, [std,] mean_grad[, std_grad]);
            # the prior at the point and its d forward steps in one call
            steps = X[0] + np.vstack([np.zeros(X.shape[1]), GRAD_STEP * np.eye(X.shape[1])])
            m = self.prior(steps)
            out[0] = out[0] + m[:1]
            at = 2 if (return_std or return_cov) else 1
            out[at] = out[at] + (m[1:] - m[0]) / GRAD_STEP
            return tuple(out)

    PriorMeanGP.prior = staticmethod(prior)
    PriorMeanGP.__name__ = PriorMeanGP.__qualname__ = "PriorMean" + base.__name__
    return PriorMeanGP(**estimator.get_params(deep=False))
