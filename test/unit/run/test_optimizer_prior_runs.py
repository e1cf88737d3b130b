"""Warm start from earlier runs (prior_runs.py + ExpressionOptimizer.warm_start)."""
import json
import os

import numpy as np
import pytest
import yaml

from borfeo_ros.emotions import EMOTIONS
from borfeo_ros.robot.robot_file import load_robot
from borfeo_ros.robot.space import ParameterSpace
from borfeo_ros.run.optimizer import ExpressionOptimizer
from borfeo_ros.run.prior_runs import find_prior_runs, load_prior_trials, split_dirs, subsample
from helpers import NIKOLA

ROBOT = load_robot(NIKOLA)
SPACE = ParameterSpace(ROBOT, "symmetric", "signed")
SETTINGS = {"space": "symmetric", "antagonists": "signed", "objective": "target"}


def scores_of(objective, emotion="fear"):
    """Seven scores whose `emotion` score is `objective`, the rest sharing what is left."""
    rest = (1.0 - objective) / (len(EMOTIONS) - 1)
    return {e: (objective if e == emotion else rest) for e in EMOTIONS}


def make_run(root, name, emotion="fear", sha=None, trials=(), **cfg):
    d = os.path.join(str(root), name)
    os.makedirs(d)
    config = dict(SETTINGS, emotion=emotion, robot={"sha256": sha or ROBOT.sha256}, **cfg)
    with open(os.path.join(d, "run.yaml"), "w") as f:
        yaml.safe_dump(config, f)
    with open(os.path.join(d, "trials.jsonl"), "w") as f:
        for i, t in enumerate(trials):
            f.write(json.dumps(dict(t, index=i)) + "\n")
    return d


def pts(n, seed=0):
    rng = np.random.default_rng(seed)
    return [[int(rng.integers(lo, hi + 1)) for lo, hi in SPACE.bounds] for _ in range(n)]


def test_runs_of_any_emotion_on_the_same_robot_and_space_are_found(tmp_path):
    good = make_run(tmp_path, "fear_1")
    make_run(tmp_path, "fear_2", sha="0" * 64)                    # another robot file
    sad = make_run(tmp_path, "sad_1", emotion="sadness")          # another emotion: every trial teaches fear too
    make_run(tmp_path, "fear_3", space="asymmetric")
    os.makedirs(os.path.join(str(tmp_path), "not_a_run"))
    assert find_prior_runs(str(tmp_path), "fear", ROBOT.sha256, SETTINGS) == [good, sad]
    assert find_prior_runs(str(tmp_path), "fear", ROBOT.sha256, SETTINGS, exclude=[good]) == [sad]
    assert find_prior_runs(str(tmp_path / "missing"), "fear", ROBOT.sha256) == []


def test_loading_keeps_ok_trials_and_hidden_poses_and_refuses_a_wrong_run(tmp_path):
    p = pts(4)
    d = make_run(tmp_path, "fear_1", trials=[
        {"params": p[0], "objective": 0.3, "status": "ok", "scores": scores_of(0.3)},
        {"params": p[1], "objective": None, "status": "failed", "failure_cause": "pose"},
        {"params": p[2], "objective": None, "status": "failed", "failure_cause": "robot"},
        {"params": p[3] + [0], "objective": 0.9, "status": "ok", "scores": scores_of(0.9)},   # another space's
        {"params": p[3], "objective": 0.2, "status": "ok", "phase": "confirm", "scores": scores_of(0.2)}])
    prior = load_prior_trials([d], "fear", ROBOT.sha256, SPACE, SETTINGS)
    assert prior.xs == [p[0], p[3]] and prior.ys == [0.3, 0.2]
    assert prior.hidden == [p[1]]
    assert prior.record()["runs"][0] == {"dir": d, "used": 2, "outside_space": 1}
    other = make_run(tmp_path, "fear_other", sha="f" * 64)
    refusal = "robot.sha256: that run has 'ffffffffffff', this one '%s'" % ROBOT.sha256[:12]
    with pytest.raises(ValueError, match=refusal):
        load_prior_trials([d, other], "fear", ROBOT.sha256, SPACE, SETTINGS)
    with pytest.raises(ValueError, match="not a run directory"):
        load_prior_trials([str(tmp_path)], "fear", ROBOT.sha256, SPACE, SETTINGS)
    lenient = load_prior_trials([d, other], "fear", ROBOT.sha256, SPACE, SETTINGS, strict=False)
    assert len(lenient) == 2 and "skipped" in lenient.runs[1]
    with pytest.raises(ValueError):
        load_prior_trials([d], "fear", "", SPACE)
    assert split_dirs(" a, b ,,") == ["a", "b"] and split_dirs("") == []


def test_a_warm_started_optimizer_is_guided_from_its_first_trial():
    lo, hi = SPACE.bounds[0]
    xs = pts(15, seed=4)
    ys = [float(np.exp(-10 * ((x[0] - lo) / float(hi - lo) - 0.9) ** 2)) for x in xs]
    cold = ExpressionOptimizer(SPACE, n_initial=10, seed=0)
    warm = ExpressionOptimizer(SPACE, n_initial=10, seed=0)
    warm.warm_start(xs, ys, hidden=[pts(1, seed=9)[0]])
    assert cold.in_initial_phase and not warm.in_initial_phase
    assert warm.n_told == 16                                  # 15 values + 1 hidden pose told as the worst
    x, phase = warm.ask()
    assert phase == "model"
    assert x not in xs                                        # a new point, not a repeat
    mu = warm.posterior_mean([x, min(xs, key=lambda p: p[0])])
    assert mu[0] > mu[1]                                      # it goes where the prior runs pointed
    with pytest.raises(ValueError):
        warm.warm_start(xs, ys[:-1])


# ---- every trial teaches every emotion -----------------------------------------------------
def simulated_run(root, objective, emotion="sadness"):
    """A short run of the runner on the analytic face (the seven scores logged), scored by analytic 1."""
    from test_run_runner import make_runner, run
    runner = make_runner(root, objective=objective, n_trials=5, n_initial=2, confirm_top=0)
    return run(runner, plan=runner.prepare(emotion)).run_dir


@pytest.fixture(scope="module")
def simulated_runs(tmp_path_factory):
    root = tmp_path_factory.mktemp("runs")
    return {kind: simulated_run(root, kind) for kind in ("target", "normalized", "margin")}


@pytest.mark.parametrize("kind", ["target", "normalized", "margin"])
def test_a_trial_valued_for_its_own_run_is_what_that_run_logged(simulated_runs, kind):
    from borfeo_ros.run.trial_log import read_trials
    d = simulated_runs[kind]
    logged = [t for t in read_trials(d)[0] if t["status"] == "ok"]
    settings = dict(SETTINGS, objective=kind, scorer={"backend": "analytic", "version": "1"})
    space = ParameterSpace(ROBOT, "symmetric", "signed")
    prior = load_prior_trials([d], "sadness", ROBOT.sha256, space, settings)
    assert prior.xs == [t["params"] for t in logged]
    assert prior.ys == pytest.approx([t["objective"] for t in logged], abs=1e-12)
    assert prior.runs == [{"dir": d, "used": len(logged)}]


@pytest.mark.parametrize("kind", ["target", "normalized", "margin"])
def test_a_trial_of_another_emotions_run_is_valued_from_its_logged_scores(simulated_runs, kind):
    from borfeo_ros.emotions import EMOTIONS
    from borfeo_ros.run.objective import objective_value
    from borfeo_ros.run.trial_log import read_trials
    dirs = [simulated_runs[k] for k in ("target", "normalized", "margin")]
    prior = load_prior_trials(dirs, "fear", ROBOT.sha256, SPACE, dict(SETTINGS, objective=kind))
    expected = [objective_value([t["scores"][e] for e in EMOTIONS], "fear", kind)
                for d in dirs for t in read_trials(d)[0] if t["status"] == "ok"]
    assert prior.ys == pytest.approx(expected, abs=1e-12) and len(expected) >= 12
    assert [r["emotion"] for r in prior.runs] == ["sadness"] * 3
    assert prior.scores[0] == [read_trials(dirs[0])[0][0]["scores"][e] for e in EMOTIONS]


@pytest.mark.parametrize("change, key, theirs, ours", [
    (dict(space="asymmetric"), "space", "asymmetric", "symmetric"),
    (dict(antagonists="split"), "antagonists", "split", "signed"),
    (dict(face_lock="on"), "face_lock", "on", "auto"),
    (dict(scorer={"backend": "pyfeat", "version": "1"}), "scorer.backend", "pyfeat", "analytic"),
    (dict(scorer={"backend": "analytic", "version": "2"}), "scorer.version", "2", "1"),
])
def test_a_named_run_that_does_not_match_is_refused_naming_key_theirs_and_ours(tmp_path, change, key, theirs,
                                                                              ours):
    settings = dict(SETTINGS, face_lock="auto", scorer={"backend": "analytic", "version": "1"})
    base = dict(face_lock="auto", scorer={"backend": "analytic", "version": "1"})
    d = make_run(tmp_path, "sadness_1", emotion="sadness", **dict(base, **change))
    with pytest.raises(ValueError) as e:
        load_prior_trials([d], "fear", ROBOT.sha256, SPACE, settings)
    assert "%s: that run has %r, this one %r" % (key, theirs, ours) in str(e.value)
    lenient = load_prior_trials([d], "fear", ROBOT.sha256, SPACE, settings, strict=False)
    assert key in lenient.runs[0]["skipped"] and len(lenient) == 0
    ok = make_run(tmp_path, "sadness_2", emotion="sadness", **base)
    assert find_prior_runs(str(tmp_path), "fear", ROBOT.sha256, settings) == [ok]


def test_a_rated_objective_needs_a_run_of_the_same_emotion_and_objective(tmp_path):
    p = pts(2)
    trials = [{"params": p[0], "objective": 0.4, "status": "ok", "scores": scores_of(0.1)}]
    rated = dict(SETTINGS, objective="human")
    d = make_run(tmp_path, "fear_1", trials=trials, objective="human")
    other = make_run(tmp_path, "sad_1", emotion="sadness", trials=trials, objective="human")
    assert load_prior_trials([d], "fear", ROBOT.sha256, SPACE, rated).ys == [0.4]     # the rating, logged
    with pytest.raises(ValueError, match="emotion: that run has 'sadness', this one 'fear'"):
        load_prior_trials([other], "fear", ROBOT.sha256, SPACE, rated)
    with pytest.raises(ValueError, match="objective: that run has 'target', this one 'human'"):
        load_prior_trials([make_run(tmp_path, "fear_2", trials=trials)], "fear", ROBOT.sha256, SPACE, rated)
    # A rated run's machine scores value a target run.
    assert load_prior_trials([other], "fear", ROBOT.sha256, SPACE, SETTINGS).ys == [pytest.approx(0.1)]


def test_trials_without_usable_scores_are_skipped_and_counted(tmp_path):
    p = pts(4)
    broken = dict(scores_of(0.5), anger="high")
    d = make_run(tmp_path, "sad_1", emotion="sadness", trials=[
        {"params": p[0], "objective": 0.3, "status": "ok", "scores": scores_of(0.3)},
        {"params": p[1], "objective": 0.3, "status": "ok"},
        {"params": p[2], "objective": 0.3, "status": "ok", "scores": broken},
        {"params": p[3], "objective": 0.3, "status": "ok", "scores": [0.1] * 6}])
    prior = load_prior_trials([d], "fear", ROBOT.sha256, SPACE, SETTINGS)
    assert prior.xs == [p[0]] and prior.ys == [pytest.approx(0.3)]
    assert prior.runs == [{"dir": d, "used": 1, "emotion": "sadness", "no_scores": 3}]


def test_mix_and_imitate_are_recomputed_from_the_logged_scores_of_any_run(tmp_path):
    from borfeo_ros.run.objective import objective_value, parse_mix, parse_profile
    p = pts(3, seed=5)
    logged = [scores_of(0.3), scores_of(0.7, "happiness"), scores_of(0.5, "surprise")]
    d = make_run(tmp_path, "sad_1", emotion="sadness", trials=[
        {"params": x, "objective": 0.1, "status": "ok", "scores": s} for x, s in zip(p, logged)])
    weights = parse_mix("happiness:0.6,surprise:0.4")
    mix = load_prior_trials([d], "happiness", ROBOT.sha256, SPACE,
                            dict(SETTINGS, objective="mix", vector=list(weights)))
    # by hand: 0.6 * happiness + 0.4 * surprise of each trial's scores
    rest = [0.7 / 6, 0.3 / 6, 0.5 / 6]
    assert mix.ys == pytest.approx([rest[0], 0.6 * 0.7 + 0.4 * rest[1], 0.6 * rest[2] + 0.4 * 0.5])
    profile = parse_profile(",".join(str(logged[1][e]) for e in EMOTIONS))
    imitate = load_prior_trials([d], "happiness", ROBOT.sha256, SPACE,
                                dict(SETTINGS, objective="imitate", vector=list(profile)))
    assert imitate.ys[1] == pytest.approx(1.0)
    assert imitate.ys == pytest.approx([objective_value([s[e] for e in EMOTIONS], "happiness", "imitate",
                                                        vector=profile) for s in logged])
    assert mix.record()["runs"][0] == {"dir": d, "used": 3, "emotion": "sadness"}


def loaded(tmp_path, n, seed=0):
    """n fear trials of two earlier runs, loaded: objective 0..1 at random poses."""
    rng = np.random.default_rng(seed)
    ys = rng.random(n)
    trials = [{"params": p, "status": "ok", "scores": scores_of(float(y))} for p, y in zip(pts(n, seed), ys)]
    dirs = [make_run(tmp_path, "fear_a", trials=trials[:n // 2]), make_run(tmp_path, "sad_b", emotion="sadness",
                                                                             trials=trials[n // 2:])]
    return load_prior_trials(dirs, "fear", ROBOT.sha256, SPACE, SETTINGS)


def test_subsample_keeps_the_best_half_and_spreads_the_rest_deterministically(tmp_path):
    prior = loaded(tmp_path, 120)
    best = sorted(range(120), key=lambda i: -prior.ys[i])[:20]
    taken = subsample(prior, 40, SPACE, seed=3)
    again = subsample(loaded(tmp_path / "again", 120), 40, SPACE, seed=3)
    assert len(taken) == 40 and taken.xs == again.xs and taken.ys == again.ys
    assert all(prior.xs[i] in taken.xs for i in best)               # the best half of the cap
    # the rest lie farther apart than 20 random trials of the others do
    rest = np.array([x for x in taken.xs if x not in [prior.xs[i] for i in best]], dtype=float)
    others = np.array([prior.xs[i] for i in range(120) if i not in best][:20], dtype=float)

    def closest(a):
        d = np.linalg.norm(a[:, None] - a[None], axis=-1)
        return np.min(d + np.eye(len(a)) * 1e9)
    assert len(rest) == 20 and closest(rest) > closest(others)
    record = taken.record()
    assert record["trials"] == 40 and record["available"] == 120
    assert sum(r["told"] for r in record["runs"]) == 40 and [r["used"] for r in record["runs"]] == [60, 60]
    # scores and directories follow their trials
    assert all(taken.ys[k] == prior.ys[prior.xs.index(x)] for k, x in enumerate(taken.xs))


def test_subsample_of_no_more_trials_than_the_cap_or_cap_0_keeps_them_all(tmp_path):
    prior = loaded(tmp_path, 30)
    assert subsample(prior, 30, SPACE) is prior and prior.record()["available"] == 30
    assert len(subsample(prior, 0, SPACE)) == 30
    assert len(subsample(prior, 1, SPACE, seed=5)) == 1


def test_the_face_box_to_keep_is_the_one_most_earlier_trials_were_scored_in(tmp_path):
    ok = [{"params": p, "objective": 0.3, "status": "ok", "scores": scores_of(0.3)} for p in pts(5, seed=3)]
    a = make_run(tmp_path, "babble_1", trials=ok[:3], face_box_locked=[190, 84, 272, 272])
    b = make_run(tmp_path, "fear_2", trials=ok[3:], face_box_locked=[176, 76, 288, 288])
    c = make_run(tmp_path, "fear_3", trials=ok[:1])                      # an unlocked run
    prior = load_prior_trials([a, b, c], "fear", ROBOT.sha256, SPACE, SETTINGS)
    assert prior.face_box() == [190, 84, 272, 272]
    assert [set(r) for r in prior.record()["runs"]] == [{"dir", "used"}] * 3     # run.yaml's record as before
    assert subsample(prior, 2, SPACE, seed=0).face_box() in ([190, 84, 272, 272], [176, 76, 288, 288])
    assert load_prior_trials([c], "fear", ROBOT.sha256, SPACE, SETTINGS).face_box() is None
