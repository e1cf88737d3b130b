"""Thompson sampling on the exploring proposals (ExpressionOptimizer thompson_*)."""
import numpy as np
import pytest

from borfeo_ros.run.optimizer import ExpressionOptimizer
from optimizer_helpers import SPACE, SPAN, fill


def test_which_proposals_are_drawn_by_thompson_sampling():
    opt = ExpressionOptimizer(SPACE, thompson_from=11, thompson_every=2, kappa_exploit=0.5, kappa_exploit_from=30)
    drawn = [n for n in range(1, 40) if opt._thompson_at(n)]
    # from 11 every other one; after 30 the exploiting proposals (32, 34, ...) keep GP-UCB
    assert drawn == [11, 13, 15, 17, 19, 21, 23, 25, 27, 29, 31, 33, 35, 37, 39]
    every = ExpressionOptimizer(SPACE, thompson_from=20)
    assert [n for n in range(1, 40) if every._thompson_at(n)] == list(range(20, 40))
    # thompson_from 1 (RunConfig's thompson_every): counted from the model's first
    # proposal, here after the prototype and 7 space-filling points
    first = ExpressionOptimizer(SPACE, n_initial=7, n_seeds=1, thompson_from=1, thompson_every=3,
                                kappa_exploit=0.5, kappa_exploit_from=30)
    assert [n for n in range(1, 50) if first._thompson_at(n)] == [8, 11, 14, 17, 20, 23, 26, 29, 35, 41, 47]
    default = ExpressionOptimizer(SPACE)
    assert not any(default._thompson_at(n) for n in range(200))   # off by default
    for bad in (dict(thompson_from=-1), dict(thompson_every=0), dict(thompson_redraw=0),
                dict(thompson_from=5, thompson_candidates=0, thompson_local=0)):
        with pytest.raises(ValueError):
            ExpressionOptimizer(SPACE, **bad)


def test_a_thompson_proposal_is_a_draw_of_the_posterior_not_its_maximum():
    opt = ExpressionOptimizer(SPACE, n_initial=5, seed=3, thompson_from=6, thompson_candidates=400,
                              thompson_local=100)
    centre = fill(opt, 60, seed=3, width=3.0, at=0.5, centre_first=False)
    bump = lambda x: float(np.exp(-3 * np.sum(((np.array(x) - centre) / SPAN) ** 2)))  # noqa: E731
    draws = [opt._thompson() for _ in range(12)]
    for x in draws:
        assert all(lo <= v <= hi for v, (lo, hi) in zip(x, SPACE.bounds))
    # different draws propose different points...
    assert len({tuple(x) for x in draws}) >= 6
    # ...where the model puts the bump: far better than points drawn at random
    rng = np.random.default_rng(0)
    rand = [SPACE.repaired([int(rng.integers(a, b + 1)) for a, b in SPACE.bounds]) for _ in range(200)]
    assert np.median([bump(SPACE.repaired(x)) for x in draws]) > 2 * np.median([bump(x) for x in rand])


def test_copies_of_the_best_points_redraw_one_to_thompson_redraw_coordinates():
    opt = ExpressionOptimizer(SPACE, n_initial=5, seed=4, thompson_from=6, thompson_top=1, thompson_redraw=2)
    centre = np.array(fill(opt, 12), dtype=int)     # the best point seen
    copies = opt._candidates_around_best(300)
    changed = (copies != centre).sum(axis=1)
    assert changed.max() <= 2 and (changed >= 1).mean() > 0.95    # a redraw may hit the same value
    assert len(set(np.nonzero(copies != centre)[1])) == len(SPACE.bounds)   # every axis gets moved


def test_a_run_with_thompson_sampling_asks_repaired_points_and_gets_skopts_search_back():
    opt = ExpressionOptimizer(SPACE, n_initial=4, seed=1, thompson_from=6, thompson_every=2)
    for n in range(1, 12):
        x, phase = opt.ask()
        assert SPACE.repaired(x) == x and phase == ("initial" if n <= 4 else "model")
        opt.tell(x, float(np.exp(-np.sum(((np.array(x) - 40) / SPAN) ** 2))))
        # skopt's acquisition search is cut to one point only for a tell whose next proposal is drawn
        assert opt.skopt_optimizer.n_points == 2000
    same = ExpressionOptimizer(SPACE, n_initial=4, seed=1, thompson_from=6, thompson_every=2)
    for _ in range(1, 12):
        x, _ = same.ask()
        same.tell(x, float(np.exp(-np.sum(((np.array(x) - 40) / SPAN) ** 2))))
    assert same.skopt_optimizer.Xi == opt.skopt_optimizer.Xi        # seeded: the same run again
