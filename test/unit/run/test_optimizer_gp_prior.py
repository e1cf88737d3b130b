"""The dimension-scaled MAP GP (gp_prior.py): the prior's gradient, the MAP
objective's gradient, what the prior does to a fit, warm starts."""
import math

import numpy as np
import pytest

from borfeo_ros.robot.robot_file import load_robot
from borfeo_ros.robot.space import ParameterSpace
from borfeo_ros.run.gp_prior import (
    NOISE_LOC,
    MapFit,
    MapGaussianProcess,
    MaxLikelihoodFit,
    length_scale_prior,
    log_prior,
    make_map_gp,
)
from borfeo_ros.run.optimizer import ExpressionOptimizer
from helpers import NIKOLA


def numeric_grad(f, x, h=1e-6):
    g = np.zeros_like(x)
    for i in range(len(x)):
        e = np.zeros_like(x)
        e[i] = h
        g[i] = (f(x + e) - f(x - e)) / (2 * h)
    return g


def test_length_scale_prior_grows_with_sqrt_d():
    loc1, s = length_scale_prior(1)
    loc12, _ = length_scale_prior(12)
    assert s == pytest.approx(math.sqrt(3))
    assert loc1 == pytest.approx(math.sqrt(2))
    # the median length scale exp(loc) grows like sqrt(d)
    assert math.exp(loc12) / math.exp(loc1) == pytest.approx(math.sqrt(12))
    with pytest.raises(ValueError):
        length_scale_prior(0)


def test_log_prior_gradient_matches_finite_differences():
    loc = np.array([2.6, 2.6, np.nan, NOISE_LOC])
    scale = np.array([1.7, 1.7, 1.0, 1.0])
    theta = np.array([-1.3, 0.4, 5.0, -2.0])
    value, grad = log_prior(theta, loc, scale)
    num = numeric_grad(lambda t: log_prior(t, loc, scale)[0], theta)
    assert np.allclose(grad, num, atol=1e-6)
    assert grad[2] == 0.0                      # no prior on a NaN entry
    # the log density of the parameter itself peaks at its mode exp(loc - s^2)
    mode = loc[0] - scale[0] ** 2
    assert log_prior(np.array([mode]), loc[:1], scale[:1])[1][0] == pytest.approx(0.0, abs=1e-12)
    # and matches scipy's log-normal pdf
    from scipy.stats import lognorm
    ref = lognorm(s=scale[0], scale=math.exp(loc[0])).logpdf(math.exp(theta[0]))
    assert log_prior(theta[:1], loc[:1], scale[:1])[0] == pytest.approx(ref)


def _data(n=25, d=4, seed=0):
    rng = np.random.default_rng(seed)
    X = rng.uniform(0, 1, size=(n, d))
    y = np.sin(6 * X[:, 0]) + 0.05 * rng.normal(size=n)   # only dimension 0 matters
    return X, y


def test_map_objective_gradient_matches_finite_differences():
    X, y = _data()
    gp = make_map_gp(X.shape[1])
    gp.fit(X, y)
    fit = gp.optimizer
    captured = {}

    def spy(obj_func, theta0, bounds):
        captured["obj"] = obj_func
        return fit(obj_func, theta0, bounds)

    gp2 = make_map_gp(X.shape[1])
    gp2.set_params(optimizer=spy)
    gp2.fit(X, y)
    obj = captured["obj"]

    def f(theta):
        nll, _ = obj(theta, eval_gradient=True)
        return nll - log_prior(theta, fit.loc, fit.scale)[0]

    theta = gp2.theta_map_ + 0.3
    nll, g = obj(theta, eval_gradient=True)
    grad = g - log_prior(theta, fit.loc, fit.scale)[1]
    assert np.allclose(grad, numeric_grad(f, theta, 1e-5), rtol=1e-3, atol=1e-4)


def test_map_fit_learns_the_relevant_dimension_and_the_noise():
    X, y = _data(n=30)
    gp = make_map_gp(X.shape[1]).fit(X, y)
    ls = np.exp(gp.theta_map_[:-1])
    assert ls[0] < 0.5 * min(ls[1:])          # the one dimension that matters is short
    assert gp.noise_ < 0.05                   # standardized noise of a nearly noise-free sine
    mu = gp.predict(X[:5])
    assert np.allclose(mu, y[:5], atol=0.2)


def test_the_prior_keeps_length_scales_off_the_bounds_on_few_points():
    # 6 points of noise in 12 dimensions: without a prior the fit runs to a bound.
    rng = np.random.default_rng(3)
    X = rng.uniform(0, 1, size=(6, 12))
    y = rng.normal(size=6)
    gp = make_map_gp(12).fit(X, y)
    ls = np.exp(gp.theta_map_[:-1])
    b = gp.kernel.bounds[:-1]
    assert np.all(ls > math.exp(b[0, 0]) * 1.01) and np.all(ls < math.exp(b[0, 1]) * 0.99)


def test_theta0_is_where_the_fit_starts():
    X, y = _data()
    base = make_map_gp(X.shape[1])
    theta0 = base.kernel.theta + np.array([0.5, -0.5, 0.25, 0.0, -1.0])
    gp = MapGaussianProcess(**dict(base.get_params(deep=False), optimizer=None, theta0=theta0)).fit(X, y)
    # no optimizer: the kernel stays at theta0 (the noise is read back from noise_)
    assert np.allclose(gp.theta_map_, theta0)
    with pytest.raises(ValueError):
        MapFit([0.0, 0.0], [1.0, 1.0])(lambda t, eval_gradient: (0.0, np.zeros(3)), np.zeros(3),
                                       [(-1, 1)] * 3)


def test_expression_optimizer_warm_starts_the_next_fit():
    space = ParameterSpace(load_robot(NIKOLA), "symmetric", "signed")
    opt = ExpressionOptimizer(space, n_initial=5, seed=1, gp_prior="dim_scaled")
    rng = np.random.default_rng(0)
    for _ in range(7):
        x, _ = opt.ask()
        opt.tell(x, float(rng.uniform()))
    assert opt.model is not None
    assert np.array_equal(opt.skopt_optimizer.base_estimator_.theta0, opt.model.theta_map_)
    assert len(opt.posterior_mean([x])) == 1
    with pytest.raises(ValueError):
        ExpressionOptimizer(space, gp_prior="flat")


def test_from_gp_prior_until_on_skopts_own_gp_takes_over():
    """The MAP GP for the first observations, then maximum likelihood: skopt's GP, with
    an output scale, each fit started cold from skopt's initial kernel."""
    space = ParameterSpace(load_robot(NIKOLA), "symmetric", "signed")
    opt = ExpressionOptimizer(space, n_initial=4, seed=2, gp_prior="dim_scaled", gp_noise_loc=-1.0,
                              gp_prior_until=8)
    rng = np.random.default_rng(3)
    phases = []
    for _ in range(10):
        x, _ = opt.ask()
        opt.tell(x, float(rng.uniform()))
        phases.append(opt.map_phase)
    assert phases == [True] * 7 + [False] * 3          # the 8th observation is fitted by ML
    model = opt.model
    assert not isinstance(model, MapGaussianProcess) and getattr(model, "theta_map_", None) is None
    assert model.kernel_.k1.k1.constant_value != pytest.approx(1.0)     # the output scale is fitted
    assert np.allclose(opt.skopt_optimizer.base_estimator_.kernel.k2.length_scale, 1.0)    # the next fit starts cold
    with pytest.raises(ValueError):
        ExpressionOptimizer(space, gp_prior_until=-1)


def test_the_looser_maximum_likelihood_fit_ends_at_sklearns_optimum_in_fewer_evaluations():
    from sklearn.base import clone
    from skopt.space import Space
    from skopt.utils import cook_estimator
    X, y = _data(n=120)
    gp = cook_estimator("GP", space=Space([(0.0, 1.0)] * X.shape[1]), random_state=0, noise="gaussian")
    gp.set_params(n_restarts_optimizer=0)
    calls = {"sklearn": 0, "loose": 0}

    def counted(fit, name):
        def run(obj_func, theta, bounds):
            def f(t, eval_gradient=True):
                calls[name] += 1
                return obj_func(t, eval_gradient)
            return fit(f, theta, bounds)
        return run

    def sklearn_default(f, theta, bounds):
        from scipy.optimize import minimize
        res = minimize(f, theta, method="L-BFGS-B", jac=True, bounds=bounds)
        return res.x, res.fun

    tight = clone(gp).set_params(optimizer=counted(sklearn_default, "sklearn")).fit(X, y)
    loose = clone(gp).set_params(optimizer=counted(MaxLikelihoodFit(1e-6), "loose")).fit(X, y)
    assert calls["loose"] < calls["sklearn"]
    assert loose.log_marginal_likelihood_value_ == pytest.approx(tight.log_marginal_likelihood_value_, rel=1e-4)
    assert np.allclose(loose.predict(X[:10]), tight.predict(X[:10]), atol=0.02)
    # what the optimizer fits with skopt's GP
    opt = ExpressionOptimizer(ParameterSpace(load_robot(NIKOLA), "symmetric", "signed"), gp_prior="none")
    assert isinstance(opt.skopt_optimizer.base_estimator_.optimizer, MaxLikelihoodFit)
