"""warm_start:=prior_mean: a self-model of the earlier trials as the GP's prior mean
(prior_mean.py + ExpressionOptimizer.warm_start(prior_mean=...), drop_prior)."""
import numpy as np
import pytest

from borfeo_ros.emotions import EMOTIONS
from borfeo_ros.robot.robot_file import load_robot
from borfeo_ros.robot.space import ParameterSpace
from borfeo_ros.run.objective import objective_value
from borfeo_ros.run.optimizer import ExpressionOptimizer
from borfeo_ros.run.prior_mean import self_model_prior
from borfeo_ros.run.self_model import SelfModel
from helpers import NIKOLA

SPACE = ParameterSpace(load_robot(NIKOLA), "symmetric", "signed")
LO, HI = np.array(SPACE.bounds).T
# one fit and a small search of the acquisition: these tests are about the GP, not the search
FAST = dict(gp_prior="none", acq_optimizer="sampling", acq_points=20)


def poses(n, seed=0, share=1.0):
    """n repaired poses drawn in the lower `share` of each axis."""
    rng = np.random.default_rng(seed)
    top = LO + ((HI - LO) * share).astype(int)
    return [SPACE.repaired([int(v) for v in rng.integers(LO, top + 1)]) for _ in range(n)]


def slope_prior():
    slope = np.linspace(-1.0, 1.0, SPACE.n_dims)
    return slope, (lambda X: np.atleast_2d(X) @ slope)


def test_the_gp_predicts_the_prior_mean_where_it_has_no_trial_and_its_trials_where_it_has():
    slope, prior = slope_prior()
    opt = ExpressionOptimizer(SPACE, seed=0, n_seeds=1, **FAST)
    earlier = poses(20, seed=5)
    opt.warm_start(earlier, [0.5] * 20, prior_mean=prior)
    assert opt.n_told == 0 and opt.n_prior == 20       # the earlier trials are not told
    near = poses(12, share=0.1)
    opt.tell_many(near, [0.9] * len(near))
    model, space = opt.model, opt.skopt_optimizer.space
    far = [int(v) for v in HI]
    X = space.transform([far, near[0]])
    mean, _ = model.predict(X, return_std=True)
    told = -opt.warp(0.9)                 # what the GP is told of a trial (skopt minimizes)
    offset = float(np.mean(told - prior(space.transform(near))))
    # far from every trial the mean is the prior's plus the residuals' mean (skopt's GP
    # normalizes what it fits); at a trial, what it was told
    assert mean[0] == pytest.approx(prior(X[:1])[0] + offset, abs=0.3)
    assert mean[1] == pytest.approx(told, abs=0.3)
    # the mean's gradient (skopt's L-BFGS search) includes the prior's slope far from the data
    mean_too, _, grad = model.predict(X[:1], return_std=True, return_mean_grad=True)
    assert np.allclose(grad, slope, atol=0.2)
    assert float(np.ravel(mean_too)[0]) == pytest.approx(mean[0], abs=1e-9)   # the same mean either way
    assert type(opt._skopt_gp()).__name__.startswith("PriorMean")


def test_with_a_prior_mean_the_model_guides_from_the_first_trial_and_avoids_the_earlier_hidden_poses():
    _, prior = slope_prior()
    opt = ExpressionOptimizer(SPACE, seed=0, n_seeds=2, **FAST)
    hidden = poses(1, seed=9)
    opt.warm_start(poses(20, seed=5), [0.5] * 20, hidden=hidden, prior_mean=prior)
    assert opt.in_initial_phase                          # nothing known of this run yet
    opt.tell(poses(1, seed=1)[0], 0.3)
    assert not opt.in_initial_phase and opt.ask()[1] == "model"
    assert tuple(hidden[0]) in opt._avoid and opt.n_told == 1
    with pytest.raises(ValueError, match="before the run's first trial, 1 are told"):
        opt.warm_start(poses(2), [0.1, 0.2], prior_mean=prior)


def test_dropping_the_prior_mean_leaves_the_runs_own_trials_and_a_cold_starts_initial_points():
    _, prior = slope_prior()
    opt = ExpressionOptimizer(SPACE, seed=0, n_seeds=2, n_initial=5, **FAST)
    earlier = poses(20, seed=5)
    opt.warm_start(earlier, list(np.linspace(0.1, 0.6, 20)), prior_mean=prior)
    own = poses(3, seed=2)
    opt.tell_many(own, [0.2, 0.3, 0.4])
    z = opt.prior_residuals(own, [0.2, 0.3, 0.4])     # against a GP of the earlier trials alone
    assert z.shape == (3,) and np.all(np.isfinite(z))
    assert opt.drop_prior() == 20
    assert opt.n_prior == 0 and opt.prior_mean is None and opt.prior_residuals(own, [0.2, 0.3, 0.4]) is None
    assert opt.n_told == 3 and opt.in_initial_phase       # 3 of the 2 + 5 a cold start fills first
    assert not type(opt._skopt_gp()).__name__.startswith("PriorMean")
    assert opt.drop_prior() == 0


def test_the_prior_is_minus_the_warped_objective_of_the_self_models_median_scores():
    rng = np.random.default_rng(3)
    xs = poses(40, seed=4)
    scores = rng.dirichlet(np.ones(len(EMOTIONS)), size=len(xs))
    model = SelfModel(xs, scores, SPACE.bounds, seed=0)
    opt = ExpressionOptimizer(SPACE, seed=0)
    at = poses(3, seed=8)
    median = model.predict(at)[0]
    X = opt.skopt_optimizer.space.transform(at)
    for kind, vector in (("target", None), ("margin", None), ("mix", [0, 0, 0, 0.6, 0, 0, 0.4])):
        m = self_model_prior(model, opt.warp, "happiness", kind, vector)(X)
        want = [-opt.warp(objective_value(s, "happiness", kind, vector=vector)) for s in median]
        assert m == pytest.approx(want, rel=1e-6, abs=1e-6)
