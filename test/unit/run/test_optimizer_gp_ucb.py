"""GP-UCB as optimize.launch runs it: the exploiting kappa in turn, skopt's candidates, one
proposal per ask, a pose that hid the face told as the worst value, the settings by concern."""
import dataclasses

import numpy as np
import pytest

from borfeo_ros.run.config import RunConfig
from borfeo_ros.run.optimizer import ExpressionOptimizer
from borfeo_ros.run.optimizer_settings import GpUcb, OptimizerSettings
from optimizer_helpers import SPACE, SPAN, fill


def bump(x):
    return float(np.exp(-np.sum(((np.array(x) - 40) / SPAN) ** 2)))


def test_from_kappa_exploit_from_on_every_other_kappa_is_the_exploiting_one():
    s = GpUcb(kappa=1.96, kappa_exploit=0.5, kappa_exploit_from=30)
    assert [s.kappa_at(n) for n in (1, 29, 30, 31, 32, 33, 34, 99, 100)] == \
        [1.96, 1.96, 1.96, 1.96, 0.5, 1.96, 0.5, 1.96, 0.5]
    assert GpUcb(kappa=1.96, kappa_exploit=0.5, kappa_exploit_from=0).kappa_at(40) == 1.96     # 0: never
    assert GpUcb().kappa_at(500) == 1.96                                                    # the paper's
    for bad in (dict(kappa_exploit=-0.1, kappa_exploit_from=5), dict(kappa_exploit=0.5, kappa_exploit_from=-1),
                dict(kappa=-1.0), dict(acq_points=0)):
        with pytest.raises(ValueError):
            GpUcb(**bad)


def test_the_exploiting_kappa_reaches_the_proposals_in_turn():
    opt = ExpressionOptimizer(SPACE, n_initial=4, seed=1, kappa=3.0, kappa_exploit=0.25, kappa_exploit_from=6)
    kappas = []
    for n in range(1, 12):
        x, _ = opt.ask()
        opt.tell(x, float(np.sin(n)))
        kappas.append(opt.skopt_optimizer.acq_func_kwargs["kappa"])
    # kappas[i] is the one set after i + 1 observations, for the next proposal
    assert kappas == [3.0] * 7 + [0.25, 3.0, 0.25, 3.0]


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


def test_one_proposal_per_ask_and_skopt_searches_only_for_the_ones_it_makes():
    # Draws on every other model step, the exploiting steps (from 8 observations on) left to GP-UCB.
    opt = ExpressionOptimizer(SPACE, n_initial=4, seed=1, thompson_from=1, thompson_every=2,
                              kappa_exploit=0.5, kappa_exploit_from=8)
    sk = opt.skopt_optimizer
    made, full_search = [], []
    skopt_ask, skopt_tell, draw = sk.ask, sk.tell, opt._thompson

    def counted_ask(*a, **kw):
        made.append("skopt")
        return skopt_ask(*a, **kw)

    def counted_draw():
        made.append("thompson")
        return draw()

    def seen_tell(*a, **kw):
        full_search.append(sk.n_points == 2000 and sk.acq_optimizer != "sampling")
        return skopt_tell(*a, **kw)

    sk.ask, sk.tell, opt._thompson = counted_ask, seen_tell, counted_draw
    for n in range(14):
        x, _ = opt.ask()
        assert len(made) == n + 1, "ask %d built %d proposals" % (n, len(made) - n)
        opt.tell(x, bump(x))
    assert made[:4] == ["skopt"] * 4 and made[4:9] == ["thompson", "skopt"] * 2 + ["thompson"]
    assert made[9:] == ["skopt"] * 5                  # exploiting steps, and no draw due between them
    # the tell after observation i + 1 searched in full exactly when skopt made proposal i + 1
    assert [full_search[i] for i in range(3, 13)] == [made[i + 1] == "skopt" for i in range(3, 13)]


def test_a_pose_that_hid_the_face_is_told_as_the_worst_value_seen():
    opt = ExpressionOptimizer(SPACE, n_initial=5, kappa=0.0, seed=3)
    fill(opt, 40, seed=3, width=3.0, at=0.5)
    x, _ = opt.ask()
    opt.mark_face_hidden(x)
    assert opt.skopt_optimizer.yi[-1] == max(opt.skopt_optimizer.yi)    # skopt minimizes the negated worst
    assert opt.ask()[0] != x
    # before any value it waits for the first one, and is told that
    early = ExpressionOptimizer(SPACE, n_initial=3, seed=0)
    hidden, _ = early.ask()
    early.mark_face_hidden(hidden)
    assert early.n_told == 0
    seen, _ = early.ask()
    early.tell(seen, 0.4)
    assert early.skopt_optimizer.yi == [-0.4, -0.4] and early.skopt_optimizer.Xi[1] == hidden


def test_the_settings_are_grouped_by_concern_and_a_flat_option_finds_its_group():
    options = RunConfig().optimizer_options()
    s = ExpressionOptimizer(SPACE, **options).settings
    assert (s.initial.n_initial, s.ucb.kappa_exploit, s.thompson.thompson_every, s.gp.gp_prior,
            s.scale.objective_warp) == (7, 0.5, 3, "dim_scaled", "logit")
    assert set(options) <= set(OptimizerSettings.option_groups())
    groups = [getattr(OptimizerSettings(), f.name) for f in dataclasses.fields(OptimizerSettings)]
    assert len(OptimizerSettings.option_groups()) == sum(len(dataclasses.fields(g)) for g in groups)  # one name each
    assert OptimizerSettings().with_options(**s.options()) == s
    again = ExpressionOptimizer(SPACE, settings=s, kappa=1.0).settings
    assert again.ucb.kappa == 1.0 and again.gp == s.gp and again.thompson == s.thompson
    with pytest.raises(TypeError, match="unknown optimizer option kappa_final; the options are "):
        ExpressionOptimizer(SPACE, kappa_final=1.0)
