"""The acquisitions ExpressionOptimizer searches itself (acquisition.py):
LogEI (acq_func LogEI) and GP-UCB's LCB with acq_search local."""
import numpy as np
import pytest
from scipy.stats import norm

from borfeo_ros.run.acquisition import dlog_h, lcb, lcb_and_grad, log_ei, log_h, neg_log_ei_and_grad
from borfeo_ros.run.optimizer import ExpressionOptimizer
from test_optimizer_acquisition import SPACE, fill


def test_log_h_is_the_log_of_phi_plus_z_Phi_where_that_is_computable():
    z = np.linspace(-8.0, 6.0, 281)
    direct = np.log(norm.pdf(z) + z * norm.cdf(z))
    assert np.allclose(log_h(z), direct, rtol=1e-9, atol=0)


def test_log_h_stays_finite_increasing_and_on_its_asymptote_far_below_zero():
    z = -np.logspace(0, 12, 400)[::-1]          # -1e12 .. -1
    v = log_h(z)
    assert np.all(np.isfinite(v)) and np.all(np.diff(v) > 0)
    # where EI itself underflows (z < -38) the log keeps ranking the points
    assert np.exp(log_h(np.array([-40.0])))[0] == 0.0 and np.isfinite(log_h(np.array([-40.0]))[0])
    far = np.array([-1e4, -1e8])
    assert np.allclose(log_h(far), -0.5 * far ** 2 - 0.5 * np.log(2 * np.pi) - 2 * np.log(-far), rtol=1e-12)


@pytest.mark.parametrize("z0", [3.0, 0.0, -0.999, -1.0, -1.001, -7.0, -60.0, -99.99, -100.01, -5e3])
def test_dlog_h_is_the_derivative_of_log_h(z0):
    h = 1e-6 * max(1.0, abs(z0))
    numeric = (log_h(np.array([z0 + h])) - log_h(np.array([z0 - h])))[0] / (2 * h)
    assert dlog_h(np.array([z0]))[0] == pytest.approx(numeric, rel=1e-5)


def test_log_ei_is_log_of_skopt_style_ei():
    mu, std, best, xi = np.array([0.2, -0.1, 0.5]), np.array([0.3, 0.05, 0.2]), 0.0, 0.01
    z = (best - xi - mu) / std
    ei = std * (z * norm.cdf(z) + norm.pdf(z))
    assert np.allclose(np.exp(log_ei(mu, std, best, xi)), ei, rtol=1e-10)


def _fitted(**kw):
    opt = ExpressionOptimizer(SPACE, n_initial=5, seed=2, **kw)
    fill(opt, 15)
    return opt


def _point_and_batch(opt, acq):
    """(the point function L-BFGS-B minimizes, its args, the batch form to minimize)"""
    y_best = float(np.min(opt.skopt_optimizer.yi))
    if acq == "LogEI":
        return neg_log_ei_and_grad, (opt.model, y_best, 0.01), lambda mu, std: -log_ei(mu, std, y_best, 0.01)
    return lcb_and_grad, (opt.model, 1.96), lambda mu, std: lcb(mu, std, 1.96)


@pytest.mark.parametrize("acq", ["LogEI", "LCB"])
def test_the_gradient_matches_finite_differences_on_a_fitted_gp(acq):
    opt = _fitted(acq_func=acq, acq_search="local")
    point, args, _ = _point_and_batch(opt, acq)
    rng = np.random.default_rng(0)
    for _ in range(3):
        x = rng.uniform(0.05, 0.95, size=len(SPACE.bounds))
        value, grad = point(x, *args)
        for i in range(len(x)):
            e = np.zeros_like(x)
            e[i] = 1e-6
            numeric = (point(x + e, *args)[0] - point(x - e, *args)[0]) / 2e-6
            assert grad[i] == pytest.approx(numeric, rel=1e-3, abs=1e-5)


@pytest.mark.parametrize("acq", ["LogEI", "LCB"])
def test_the_searched_proposal_beats_random_points(acq):
    opt = _fitted(acq_func=acq, acq_search="local")
    sk = opt.skopt_optimizer
    _, _, batch = _point_and_batch(opt, acq)

    def value(x):    # minimized
        mu, std = opt.model.predict(sk.space.transform([x]), return_std=True)
        return float(batch(mu, std)[0])

    assert opt._own_search_at(len(sk.yi))
    x, phase = opt.ask()
    assert phase == "model" and SPACE.repaired(x) == x
    rng = np.random.default_rng(5)
    lo, hi = np.array(SPACE.bounds).T
    randoms = [SPACE.repaired([int(v) for v in rng.integers(lo, hi + 1)]) for _ in range(300)]
    # the climb from the best candidates ends below every random point (integers: a small slack)
    assert value(x) <= min(value(p) for p in randoms) + 0.05


def test_unknown_acquisitions_are_refused():
    with pytest.raises(ValueError):
        ExpressionOptimizer(SPACE, acq_func="logei")
    with pytest.raises(ValueError):
        ExpressionOptimizer(SPACE, acq_search="lbfgs")
    with pytest.raises(ValueError):
        ExpressionOptimizer(SPACE, acq_bound_points=-1)
