"""The optimizer variants the benchmarks still run (benchmarks/proposers/): LogEI and GP-UCB
searched by borfeo itself (acquisition.py, searched.py), the face-visibility model for poses
that hid the face (face_visibility.py), and the `borfeo:option=value` strings that reach them."""
import os
import re
import sys

import numpy as np
import pytest
from scipy.stats import norm

from helpers import NIKOLA, REPO
from optimizer_helpers import SPACE, SPAN, fill

sys.path.insert(0, os.path.join(REPO, "benchmarks"))
import common  # noqa: E402
from borfeo_ros.run.optimizer import ExpressionOptimizer  # noqa: E402
from proposers import make_optimizer  # noqa: E402
from proposers.acquisition import dlog_h, lcb, lcb_and_grad, log_ei, log_h, neg_log_ei_and_grad  # noqa: E402
from proposers.face_visibility import FaceVisibility, length_scales  # noqa: E402
from proposers.searched import SearchedAcquisition  # noqa: E402


# ---- the method strings ---------------------------------------------------------------------
def test_a_variant_string_builds_its_proposer_and_the_launch_string_the_launch_optimizer():
    _, kw = common.parse_variant("borfeo:acq_func=LogEI,acq_bound_points=0")
    opt = common.make_borfeo(SPACE, **kw)
    assert isinstance(opt, SearchedAcquisition) and (opt.acq_func, opt.acq_bound_points) == ("LogEI", 0)
    assert opt.settings.initial.n_initial == 7 and opt.settings.gp.gp_prior == "dim_scaled"   # the launch's
    assert type(common.make_borfeo(SPACE, kappa=1.0)) is ExpressionOptimizer
    assert isinstance(make_optimizer(SPACE, hidden_face="model"), SearchedAcquisition)
    # a deleted option that asks for what the optimizer runs anyway (an old method string)
    assert type(make_optimizer(SPACE, local_starts=0, kappa_final=None, gp_warm_start=False)) is ExpressionOptimizer


@pytest.mark.parametrize("options, recorded", [
    (dict(kappa_final=1.0, kappa_decay_from=30, kappa_decay_to=70), "kappa_decay_from (the falling kappa"),
    (dict(gp_warm_start=True), "gp_warm_start (the maximum-likelihood fit warm-started from the last kernel"),
    (dict(thompson_scale=0.5), "thompson_scale (a tempered Thompson draw"),
    (dict(local_starts=3), "local_starts (local refinement"),
    (dict(acq_func="EI"), "acq_func=EI (skopt's EI, throughout or in trials 11-30"),
])
def test_a_deleted_variant_is_refused_with_where_its_figures_are(options, recorded):
    said = r"removed from the optimizer, recorded in docs/benchmarks.md \('Tried and rejected'\): .*"
    said += re.escape(recorded)
    with pytest.raises(ValueError, match=said):
        make_optimizer(SPACE, **options)


def test_a_bad_variant_setting_is_refused():
    for bad in (dict(acq_func="logei"), dict(acq_search="lbfgs"), dict(acq_bound_points=-1),
                dict(hidden_face="ignore")):
        with pytest.raises(ValueError):
            SearchedAcquisition(SPACE, **bad)


# ---- LogEI and the LCB, searched here ---------------------------------------------------------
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
    opt = SearchedAcquisition(SPACE, n_initial=5, seed=2, **kw)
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

    assert opt._own_search_at(len(sk.yi)) and not opt._skopt_proposes(len(sk.yi))
    x, phase = opt.ask()
    assert phase == "model" and SPACE.repaired(x) == x
    rng = np.random.default_rng(5)
    lo, hi = np.array(SPACE.bounds).T
    randoms = [SPACE.repaired([int(v) for v in rng.integers(lo, hi + 1)]) for _ in range(300)]
    # the climb from the best candidates ends below every random point (integers: a small slack)
    assert value(x) <= min(value(p) for p in randoms) + 0.05


@pytest.mark.slow
def test_logei_beats_its_initial_points_in_the_run_loop(tmp_path):
    from borfeo_ros.robot.robot_file import load_robot
    from borfeo_ros.run.loop import OptimizationRun, RunSettings
    from borfeo_ros.run.trial_log import RunLog, read_trials
    from rigs import AnalyticFace, InstantRobot
    robot_file = load_robot(NIKOLA)
    robot = InstantRobot(robot_file.neutral)
    face = AnalyticFace(robot_file, SPACE, [40, 100, -150, 180, 200, 60, -200, 30, 0, 90, 50, 20])
    settings = RunSettings(emotion="sadness", n_trials=30, settle=0.0, robot_retry_wait=0.0)
    log = RunLog.open_new(str(tmp_path), "sadness", {"emotion": "sadness", "seed": 0})
    opt = SearchedAcquisition(SPACE, n_initial=10, seed=0, acq_func="LogEI")
    state = OptimizationRun(settings, SPACE, opt, robot, face(robot), log, robot_file.neutral).run()
    trials, problem = read_trials(log.run_dir)
    assert problem is None and [t["phase"] for t in trials] == ["initial"] * 10 + ["model"] * 20
    assert state.best_objective > max(t["objective"] for t in trials[:10]) + 0.05


# ---- a pose that hid the face, as a constraint ------------------------------------------------
def test_the_visibility_model_is_low_near_hidden_poses_and_high_near_visible_ones():
    rng = np.random.default_rng(0)
    visible = rng.random((40, 3)) * 0.6           # the box's lower part
    hidden = 0.9 + rng.random((4, 3)) * 0.1        # a corner
    model = FaceVisibility(visible, hidden, np.full(3, 0.3))
    near_hidden, near_visible = model.probability([[0.95, 0.95, 0.95], [0.3, 0.3, 0.3]])
    assert near_hidden < 0.5 < near_visible
    with pytest.raises(ValueError, match="visible and hidden"):
        FaceVisibility(visible, np.empty((0, 3)), np.full(3, 0.3))


def test_the_next_proposal_leaves_a_region_that_hid_the_face_without_a_made_up_value():
    # kappa 0: the proposal is the posterior mean's best, at the bump's centre;
    # that is where the face gets hidden, again and again.
    opt = SearchedAcquisition(SPACE, n_initial=5, kappa=0.0, seed=3, hidden_face="model")
    centre = np.array(fill(opt, 40, seed=3, width=3.0, at=0.5), dtype=float)
    told = len(opt.skopt_optimizer.yi)
    first, _ = opt.ask()
    assert np.max(np.abs(np.array(first) - centre) / SPAN) < 0.5     # the model goes for the bump
    hidden = [first]
    opt.mark_face_hidden(first)
    for _ in range(3):
        x, phase = opt.ask()
        assert phase == "model"
        # away from every pose that hid the face, where the visibility model expects a face
        assert min(np.max(np.abs(np.array(x, dtype=float) - h) / SPAN) for h in hidden) > 0.02
        assert opt._face_visible([x])[0] and not opt._face_visible([hidden[0]])[0]
        hidden.append(x)
        opt.mark_face_hidden(x)
    assert len(opt.skopt_optimizer.yi) == told       # nothing told for the hidden poses


def test_length_scales_are_read_from_the_fitted_kernel():
    opt = ExpressionOptimizer(SPACE, n_initial=5, seed=1)
    fill(opt, 20, seed=1)
    scales = length_scales(opt.model.kernel_)
    assert scales.shape == (len(SPACE.bounds),) and np.all(scales > 0)


# ---- the babble's turns by hoped-for gain (gain_turns.py) -------------------------------------------
def test_the_gain_led_babble_gives_the_turn_to_the_emotion_that_hopes_most_and_keeps_every_one_in():
    from borfeo_ros.emotions import EMOTIONS
    from borfeo_ros.run.babble import TARGETS, BabbleProposer
    from proposers.gain_turns import MAX_WAIT, GainTurnsBabble, ucb_gain

    points = []
    filler = BabbleProposer(SPACE, seed=10)      # not the sequence the proposer fills the space with
    for _ in range(120):
        p, _ = filler.ask()
        filler.tell(p, 0.5)
        points.append(p)

    class Hoping:
        """An emotion's optimizer that asks the next of the shared points and hopes for `gain`."""

        def __init__(self, gain):
            self.gain, self.n_told = gain, 0

        def ask(self):
            return points.pop(0), "model"

        def tell_many(self, xs, ys):
            self.n_told += len(xs)

        def mark_failed(self, x):
            pass

    hopes = iter([0.5, 0.5, 0.5, 3.0, 0.5, 0.2])          # TARGETS order: happiness hopes most
    proposer = GainTurnsBabble(SPACE, seed=9, search_after=3, make_optimizer=lambda: Hoping(next(hopes)),
                               gain_of=lambda opt, point: opt.gain)
    turns = []
    for _ in range(3 + 6 + 72):
        turns.append(proposer.searching())
        p, _ = proposer.ask()
        proposer.tell_scores(p, [1.0 / len(EMOTIONS)] * len(EMOTIONS))
    turns = turns[3:]
    assert turns[:6] == list(TARGETS)                      # each has a turn first
    assert set(turns[6:13]) == {"happiness"}               # then the most hopeful, until another waited
    for e in TARGETS:
        if e != "happiness":                               # then once in MAX_WAIT + 1 trials
            at = [k for k, t in enumerate(turns) if t == e]
            assert max(b - a for a, b in zip(at, at[1:])) == MAX_WAIT + 1
    assert turns.count("happiness") > 4 * turns.count("anger")
    # the real measure: GP-UCB above the best told, on the told (negated) scale; none before a model
    opt = ExpressionOptimizer(SPACE, seed=0)
    assert ucb_gain(opt, points[0]) is None
    fill(opt, 12)
    gain = ucb_gain(opt, points[0])
    mu, sd = opt.model.predict(opt._opt.space.transform([points[0]]), return_std=True)
    assert gain == pytest.approx(min(opt._opt.yi) - mu[0] + opt.settings.ucb.kappa * sd[0])


class AskingOptimizer:
    """An emotion's optimizer that asks the next point of `filler` (not the babble's own
    sequence) and counts what it is told."""

    def __init__(self, filler):
        self.filler, self.n_told, self.asked = filler, 0, 0

    def ask(self):
        self.asked += 1
        p, _ = self.filler.ask()
        self.filler.tell(p, 0.5)
        return p, "model"

    def tell_many(self, xs, ys):
        self.n_told += len(xs)


def babble_with_stand_ins(cls, n, **kwargs):
    """(proposer, {emotion: its AskingOptimizer}, the turns) after n trials of even scores."""
    from borfeo_ros.emotions import EMOTIONS
    from borfeo_ros.run.babble import TARGETS, BabbleProposer

    filler, made = BabbleProposer(SPACE, seed=10), []

    def make_optimizer():
        made.append(AskingOptimizer(filler))
        return made[-1]
    proposer = cls(SPACE, seed=9, search_after=4, make_optimizer=make_optimizer, **kwargs)
    turns = []
    for _ in range(n):
        turns.append(proposer.searching())
        p, _ = proposer.ask()
        proposer.tell_scores(p, [1.0 / len(EMOTIONS)] * len(EMOTIONS))
    return proposer, dict(zip(TARGETS, made)), turns


def test_the_focused_babble_searches_its_emotions_in_turn_each_told_every_trial():
    from proposers.focused_babble import FocusedBabble

    focus = ("surprise", "fear", "happiness")
    _, by_emotion, turns = babble_with_stand_ins(FocusedBabble, 4 + 12, emotions=focus)
    assert turns == [None] * 4 + list(focus) * 4
    assert [by_emotion[e].asked for e in focus] == [4, 4, 4]
    assert by_emotion["anger"].asked == by_emotion["sadness"].asked == 0
    # each was told every trial before its last turn (trial 14, 15), surprise every one for its next
    assert [by_emotion[e].n_told for e in focus] == [16, 14, 15]
    with pytest.raises(ValueError, match="distinct ones of"):
        FocusedBabble(SPACE, seed=9, search_after=4, make_optimizer=lambda: None, emotions=("fear", "joy"))
