"""Basin hops: after a stall, proposals away from the incumbent, by the model's mean."""
import numpy as np
import pytest

from borfeo_ros.run.basin_hop import BasinHop
from borfeo_ros.run.optimizer import ExpressionOptimizer
from borfeo_ros.robot.robot_file import load_robot
from borfeo_ros.robot.space import ParameterSpace
from helpers import NIKOLA

SPACE = ParameterSpace(load_robot(NIKOLA), "symmetric", "signed")


def test_a_hop_starts_after_a_stall_of_guided_trials_and_lasts_its_trials():
    hop = BasinHop(after=3, trials=2)
    for y in (0.5, 0.1, 0.2, 0.3):           # the initial design does not count
        hop.observed(y, guided=False)
    for y in (0.505, 0.4, 0.3):             # 0.505 is better, but by less than min_gain
        assert not hop.active
        hop.observed(y, guided=True)
    assert hop.active and hop.hops == 1 and hop.best == 0.505
    hop.observed(0.2, guided=True)
    assert hop.active                        # one of its two trials left
    hop.observed(0.2, guided=True)
    assert not hop.active and hop.stalled == 0


def test_a_hop_that_finds_a_better_value_ends_at_once():
    hop = BasinHop(after=1, trials=5)
    hop.observed(0.5, guided=True)
    hop.observed(0.4, guided=True)
    assert hop.active
    hop.observed(0.7, guided=True)
    assert not hop.active and hop.best == 0.7


def test_off_by_default_and_bad_settings_are_refused():
    hop = BasinHop()
    for y in np.linspace(1, 0, 50):
        hop.observed(float(y), guided=True)
    assert not hop.active and hop.hops == 0
    with pytest.raises(ValueError, match="radius > 0"):
        BasinHop(after=5, radius=0)


def test_the_proposal_is_the_best_candidate_outside_the_radius():
    hop = BasinHop(after=1, radius=0.4)
    incumbent = np.full(3, 0.5)
    # the acquisition (minimized) is best at the incumbent itself
    acq = lambda X: np.linalg.norm(np.atleast_2d(X) - incumbent, axis=1)  # noqa: E731
    x = hop.propose(acq, incumbent, np.random.default_rng(0), n_points=4000)
    assert 0.4 <= np.linalg.norm(x - incumbent) < 0.45
    # a refinement that walks back into the ball is not taken
    x = hop.propose(acq, incumbent, np.random.default_rng(0), refine=lambda x0: incumbent.copy())
    assert np.linalg.norm(x - incumbent) >= 0.4


def stalled_optimizer(**kw):
    opt = ExpressionOptimizer(SPACE, n_initial=5, seed=1, **kw)
    lo = np.array([b[0] for b in SPACE.bounds], dtype=float)
    hi = np.array([b[1] for b in SPACE.bounds], dtype=float)
    centre = np.array(SPACE.repaired([int(v) for v in lo + 0.3 * (hi - lo)]), dtype=float)
    f = lambda p: float(np.exp(-8 * np.sum(((np.array(p) - centre) / (hi - lo)) ** 2)))  # noqa: E731
    opt.tell(list(centre.astype(int)), 1.0)          # the best, found first
    for _ in range(10):      # guided from the 6th: a stall at the 8th, a hop of 5 under way
        x, _ = opt.ask()
        opt.tell(x, min(f(x), 0.9))                  # nothing beats it
    return opt, centre, lo, hi


@pytest.mark.slow
def test_after_a_stall_the_next_proposal_leaves_the_incumbents_basin():
    plain, centre, lo, hi = stalled_optimizer()
    hopping, _, _, _ = stalled_optimizer(hop_after=3, hop_radius=0.6, hop_kappa=0.0)
    assert hopping._hop.active and not plain._hop.active
    unit = lambda x: (np.array(x, dtype=float) - lo) / (hi - lo)  # noqa: E731
    assert np.linalg.norm(unit(hopping.ask()[0]) - unit(centre)) >= 0.55   # repair may move it a little
