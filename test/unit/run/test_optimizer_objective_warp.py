"""The objective's warp (objective_warp.py): what the GP is told, what comes
back in the objective's units, and the range each objective is warped on."""
import math

import numpy as np
import pytest

from borfeo_ros.robot.robot_file import load_robot
from borfeo_ros.robot.space import ParameterSpace
from borfeo_ros.run.objective import objective_range
from borfeo_ros.run.objective_warp import DEFAULT_EPS, ObjectiveWarp
from borfeo_ros.run.optimizer import ExpressionOptimizer
from helpers import NIKOLA

SPACE = ParameterSpace(load_robot(NIKOLA), "symmetric", "signed")


def logit(p):
    return math.log(p / (1.0 - p))


def test_logit_spreads_the_floor_and_maps_back():
    warp = ObjectiveWarp("logit")
    assert warp(0.5) == pytest.approx(0.0)
    assert warp(0.05) - warp(0.001) == pytest.approx(logit(0.05) - logit(0.001))   # ~4 apart
    for y in (0.001, 0.03, 0.5, 0.93, 0.999):
        assert warp.inverse(warp(y)) == pytest.approx(y)
    # the ends are clipped, so a score of exactly 0 or 1 stays finite
    assert warp(0.0) == warp(DEFAULT_EPS / 10) == pytest.approx(logit(DEFAULT_EPS))
    assert warp(1.0) == pytest.approx(-logit(DEFAULT_EPS))
    assert np.allclose(warp.inverse(np.array([-50.0, 0.0, 50.0])), [0.0, 0.5, 1.0])


def test_a_margin_is_warped_on_its_own_range_and_none_is_the_identity():
    margin = ObjectiveWarp("logit", *objective_range("margin"))
    assert margin(0.0) == pytest.approx(0.0)
    assert margin(-0.9) == pytest.approx(logit(0.05))
    assert margin.inverse(margin(-0.9)) == pytest.approx(-0.9)
    plain = ObjectiveWarp("none")
    assert plain(-3.5) == -3.5 and plain.inverse(-3.5) == -3.5
    assert objective_range("target") == objective_range("human_model") == (0.0, 1.0)
    assert objective_range("human", "margin") == (-1.0, 1.0)


@pytest.mark.parametrize("args, problem", [
    (("log",), "objective_warp must be one of none, logit"),
    (("logit", 1.0, 0.0), "low < high"),
    (("logit", 0.0, float("inf")), "finite"),
    (("logit", 0.0, 1.0, 0.5), "eps must be in"),
])
def test_a_bad_warp_is_refused(args, problem):
    with pytest.raises(ValueError, match=problem):
        ObjectiveWarp(*args)


def told(opt):
    return [-v for v in opt.skopt_optimizer.yi]


def test_the_model_is_told_the_warped_objective_and_a_hidden_face_the_warped_worst():
    opt = ExpressionOptimizer(SPACE, n_initial=3, seed=0, objective_warp="logit")
    ys = [0.002, 0.04, 0.6]
    for y in ys:
        opt.tell(opt.ask()[0], y)
    hidden, _ = opt.ask()
    opt.mark_face_hidden(hidden)
    assert told(opt) == pytest.approx([logit(y) for y in ys] + [logit(0.002)])
    plain = ExpressionOptimizer(SPACE, n_initial=3, seed=0)
    for y in ys:
        plain.tell(plain.ask()[0], y)
    assert told(plain) == pytest.approx(ys)


def test_the_posterior_mean_comes_back_in_the_objectives_units():
    rng = np.random.default_rng(3)
    opt = ExpressionOptimizer(SPACE, n_initial=4, seed=1, objective_warp="logit")
    points = []
    for _ in range(12):
        p, _ = opt.ask()
        points.append(p)
        opt.tell(p, 0.3 + 0.01 * rng.standard_normal())
    means = opt.posterior_mean(points)
    # the latent mean is about logit(0.3) = -0.85; handed back, it is the objective's 0.3
    assert np.allclose(means, 0.3, atol=0.05)
    far = [[lo for lo, _ in SPACE.bounds], [hi for _, hi in SPACE.bounds]]
    assert all(0.0 < m < 1.0 for m in opt.posterior_mean(far))
