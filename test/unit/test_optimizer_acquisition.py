"""Acquisition options of ExpressionOptimizer: EI, the kappa schedule, and local refinement from
the best points seen (local_starts)."""
import numpy as np
import pytest
from skopt.acquisition import gaussian_acquisition_1D

from borfeo_ros.run.optimizer import ExpressionOptimizer, KappaSchedule
from borfeo_ros.robot.robot_file import load_robot
from borfeo_ros.robot.space import ParameterSpace
from helpers import NIKOLA

SPACE = ParameterSpace(load_robot(NIKOLA), "symmetric", "signed")


def fill(opt, n, seed=0, width=20.0, at=0.63, centre_first=True):
    """n told points on a bump (exp(-width * squared distance), box-scaled) around
    the point `at` of the way across the box: its centre first (the best seen) and
    random points, or random points only. Returns the centre."""
    rng = np.random.default_rng(seed)
    lo = np.array([b[0] for b in SPACE.bounds], dtype=float)
    hi = np.array([b[1] for b in SPACE.bounds], dtype=float)
    centre = SPACE.repaired([int(v) for v in lo + at * (hi - lo)])
    pts = [centre] if centre_first else []
    pts += [SPACE.repaired([int(rng.integers(a, b + 1)) for a, b in SPACE.bounds]) for _ in range(n - len(pts))]
    ys = [float(np.exp(-width * np.sum(((np.array(p, dtype=float) - centre) / (hi - lo)) ** 2))) for p in pts]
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


def test_kappa_schedule_holds_then_falls_linearly_then_stays():
    s = KappaSchedule(2.0, final=0.5, decay_from=40, decay_to=90)
    assert [s.at(n) for n in (1, 40)] == [2.0, 2.0]
    assert s.at(65) == pytest.approx(1.25) and s.at(90) == s.at(150) == 0.5
    assert KappaSchedule(1.96).at(500) == 1.96          # no final: constant
    for bad in (dict(final=0.5, decay_from=50, decay_to=40), dict(final=-1.0, decay_to=10)):
        with pytest.raises(ValueError):
            KappaSchedule(2.0, **bad)


def test_from_kappa_exploit_from_on_every_other_kappa_is_the_exploiting_one():
    s = KappaSchedule(1.96, exploit=0.5, exploit_from=30)
    assert [s.at(n) for n in (1, 29, 30, 31, 32, 33, 34, 99, 100)] == \
        [1.96, 1.96, 1.96, 1.96, 0.5, 1.96, 0.5, 1.96, 0.5]
    assert KappaSchedule(1.96, exploit=0.5, exploit_from=0).at(40) == 1.96     # 0: never
    # with a decay as well, the steps between the exploiting ones follow the decay
    both = KappaSchedule(2.0, final=1.0, decay_from=10, decay_to=20, exploit=0.0, exploit_from=10)
    assert (both.at(15), both.at(16), both.at(30)) == (pytest.approx(1.5), 0.0, 0.0)
    assert both.at(31) == 1.0
    for bad in (dict(exploit=-0.1, exploit_from=5), dict(exploit=0.5, exploit_from=-1)):
        with pytest.raises(ValueError):
            KappaSchedule(1.96, **bad)


def test_the_exploiting_kappa_reaches_the_proposals_in_turn():
    opt = ExpressionOptimizer(SPACE, n_initial=4, seed=1, kappa=3.0, kappa_exploit=0.25, kappa_exploit_from=6)
    kappas = []
    for n in range(1, 12):
        x, _ = opt.ask()
        opt.tell(x, float(np.sin(n)))
        kappas.append(opt.skopt_optimizer.acq_func_kwargs["kappa"])
    # kappas[i] is the one set after i + 1 observations, for the next proposal
    assert kappas == [3.0] * 7 + [0.25, 3.0, 0.25, 3.0]


def test_the_kappa_of_the_schedule_is_the_one_the_next_proposal_uses():
    opt = ExpressionOptimizer(SPACE, n_initial=4, seed=1, kappa=3.0, kappa_final=0.0,
                              kappa_decay_from=5, kappa_decay_to=9)
    kappas = []
    for n in range(1, 12):
        x, _ = opt.ask()
        opt.tell(x, float(np.sin(n)))
        kappas.append(opt.skopt_optimizer.acq_func_kwargs["kappa"])
    assert kappas[:5] == [3.0] * 5 and kappas[6] == pytest.approx(1.5) and kappas[8:] == [0.0] * 3
    # kappa 0 late: the proposal is where the posterior mean is highest, not where it is uncertain
    sk = opt.skopt_optimizer
    x = sk.ask()
    mean_at = lambda p: -float(opt.model.predict(sk.space.transform([p]))[0])  # noqa: E731
    rng = np.random.default_rng(0)
    others = [SPACE.repaired([int(rng.integers(a, b + 1)) for a, b in SPACE.bounds]) for _ in range(200)]
    assert mean_at(x) >= max(mean_at(p) for p in others)


def test_the_acquisition_candidates_count_changes_the_model_proposals_only():
    # Another count of random candidates is another random stream for the
    # acquisition search: the space-filling points stay, the model's proposals move.
    def first(n_points, n):
        opt = ExpressionOptimizer(SPACE, n_initial=5, seed=2, acq_points=n_points)
        asked = []
        for _ in range(n):
            x, phase = opt.ask()
            asked.append((tuple(x), phase))
            opt.tell(x, float(np.sum(x)) / 1e4)
        return asked
    a, b = first(2000, 8), first(1999, 8)
    assert [p for _, p in a] == ["initial"] * 5 + ["model"] * 3
    assert a[:5] == b[:5]
    assert a[5:] != b[5:]
    assert ExpressionOptimizer(SPACE, acq_points=500).skopt_optimizer.n_points == 500
    with pytest.raises(ValueError, match="acq_points"):
        ExpressionOptimizer(SPACE, acq_points=0)
