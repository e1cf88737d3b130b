"""Past gp_refit_from observations the kernel's hyperparameters are refit only
when the data grew by gp_refit_growth; in between the posterior still takes
every new point."""
import numpy as np
import pytest

from borfeo_ros.robot.robot_file import load_robot
from borfeo_ros.robot.space import ParameterSpace
from borfeo_ros.run.optimizer import ExpressionOptimizer
from helpers import NIKOLA

SPACE = ParameterSpace(load_robot(NIKOLA), "symmetric", "signed")


def objective(p):
    u = np.array([(v - lo) / float(hi - lo) for v, (lo, hi) in zip(p, SPACE.bounds)])
    return float(0.8 * np.exp(-4.0 * np.sum((u - 0.6) ** 2)))


def hyperparameters(opt):
    return np.array(opt.model.kernel_.theta)


def test_hyperparameters_are_held_between_refits_and_the_posterior_still_learns():
    opt = ExpressionOptimizer(SPACE, n_initial=5, seed=2, gp_refit_from=12, gp_refit_growth=0.25)
    held = []
    for _n in range(1, 26):
        p, _ = opt.ask()
        before = hyperparameters(opt) if opt.model is not None else None
        opt.tell(p, objective(p))
        held.append(opt.kernel_held)
        if opt.kernel_held:
            # the previous fit's length scales and output scale, unchanged
            assert np.allclose(hyperparameters(opt)[:-1], before[:-1])
    # up to 12 observations every tell refits; then at 15 (12 * 1.25), 19 (>= 18.75) and 24
    assert [n for n, h in enumerate(held, 1) if not h] == list(range(1, 13)) + [15, 19, 24]
    # a point told while held moves the posterior mean to it
    p = [hi for _, hi in SPACE.bounds]
    far = opt.posterior_mean([p])[0]
    opt.tell(p, 0.7)
    assert opt.kernel_held
    assert opt.posterior_mean([p])[0] > far + 0.2


def test_refit_from_zero_refits_every_tell_and_bad_settings_are_refused():
    opt = ExpressionOptimizer(SPACE, n_initial=3, seed=0, gp_refit_from=0)
    for _ in range(8):
        p, _ = opt.ask()
        opt.tell(p, objective(p))
        assert not opt.kernel_held
    with pytest.raises(ValueError, match="gp_refit_from and gp_refit_growth"):
        ExpressionOptimizer(SPACE, gp_refit_growth=-0.1)
