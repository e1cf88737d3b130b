"""Acquisition options of ExpressionOptimizer: EI, and local refinement from
the best points seen (local_starts)."""
import numpy as np
import pytest
from skopt.acquisition import gaussian_acquisition_1D

from borfeo_ros.run.optimizer import ExpressionOptimizer
from borfeo_ros.robot.robot_file import load_robot
from borfeo_ros.robot.space import ParameterSpace
from helpers import NIKOLA

SPACE = ParameterSpace(load_robot(NIKOLA), "symmetric", "signed")


def fill(opt, n, seed=0):
    """n told points on a narrow bump around the first one (the best seen)."""
    rng = np.random.default_rng(seed)
    lo = np.array([b[0] for b in SPACE.bounds], dtype=float)
    hi = np.array([b[1] for b in SPACE.bounds], dtype=float)
    centre = SPACE.repaired([int(v) for v in lo + 0.63 * (hi - lo)])
    pts = [centre] + [SPACE.repaired([int(rng.integers(a, b + 1)) for a, b in SPACE.bounds]) for _ in range(n - 1)]
    ys = [float(np.exp(-20 * np.sum(((np.array(p, dtype=float) - centre) / (hi - lo)) ** 2))) for p in pts]
    opt.tell_many(pts, ys)     # one fit
    return centre


def acq(opt, x):
    sk = opt.skopt_optimizer
    return float(np.ravel(gaussian_acquisition_1D(sk.space.transform([x])[0], opt.model, float(np.min(sk.yi)),
                                                  sk.acq_func, sk.acq_func_kwargs)[0])[0])


def test_local_refinement_searches_from_the_best_point_seen():
    # kappa 0: the acquisition is the posterior mean, best near the bump's centre;
    # skopt alone picks the best of 200 random candidates (no L-BFGS).
    kw = dict(n_initial=5, kappa=0.0, seed=3, acq_optimizer="sampling")
    plain = ExpressionOptimizer(SPACE, **kw)
    local = ExpressionOptimizer(SPACE, local_starts=2, **kw)
    plain.skopt_optimizer.n_points = local.skopt_optimizer.n_points = 200
    for o in (plain, local):
        centre = fill(o, 15)
    x_plain = [int(v) for v in plain.skopt_optimizer.ask()]
    x_local = local._refine(x_plain)
    assert acq(local, x_local) < acq(local, x_plain)
    span = np.array([b[1] - b[0] for b in SPACE.bounds], dtype=float)
    d = lambda x: float(np.linalg.norm((np.array(x) - centre) / span))  # noqa: E731
    assert d(x_local) < d(x_plain)
    with pytest.raises(ValueError):
        ExpressionOptimizer(SPACE, local_starts=-1)


def test_expected_improvement_is_an_option():
    opt = ExpressionOptimizer(SPACE, n_initial=4, seed=1, acq_func="EI", xi=0.02)
    assert opt.skopt_optimizer.acq_func == "EI" and opt.skopt_optimizer.acq_func_kwargs == {"xi": 0.02}
    fill(opt, 6)
    x, phase = opt.ask()
    assert phase == "model" and SPACE.repaired(x) == x
    with pytest.raises(ValueError):
        ExpressionOptimizer(SPACE, acq_func="PI")
