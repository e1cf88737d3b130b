"""Warm start from earlier runs (prior_runs.py + ExpressionOptimizer.warm_start)."""
import json
import os

import numpy as np
import pytest
import yaml

from borfeo_ros.run.optimizer import ExpressionOptimizer
from borfeo_ros.run.prior_runs import find_prior_runs, load_prior_trials, split_dirs
from borfeo_ros.robot.robot_file import load_robot
from borfeo_ros.robot.space import ParameterSpace
from helpers import NIKOLA

ROBOT = load_robot(NIKOLA)
SPACE = ParameterSpace(ROBOT, "symmetric", "signed")
SETTINGS = {"space": "symmetric", "antagonists": "signed", "objective": "target"}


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


def test_only_runs_of_the_same_emotion_robot_and_space_are_found(tmp_path):
    good = make_run(tmp_path, "fear_1")
    make_run(tmp_path, "fear_2", sha="0" * 64)                    # another robot file
    make_run(tmp_path, "sad_1", emotion="sadness")
    make_run(tmp_path, "fear_3", space="asymmetric")
    os.makedirs(os.path.join(str(tmp_path), "not_a_run"))
    assert find_prior_runs(str(tmp_path), "fear", ROBOT.sha256, SETTINGS) == [good]
    assert find_prior_runs(str(tmp_path), "fear", ROBOT.sha256, SETTINGS, exclude=[good]) == []
    assert find_prior_runs(str(tmp_path / "missing"), "fear", ROBOT.sha256) == []


def test_loading_keeps_ok_trials_and_hidden_poses_and_refuses_a_wrong_run(tmp_path):
    p = pts(4)
    d = make_run(tmp_path, "fear_1", trials=[
        {"params": p[0], "objective": 0.3, "status": "ok"},
        {"params": p[1], "objective": None, "status": "failed", "failure_cause": "pose"},
        {"params": p[2], "objective": None, "status": "failed", "failure_cause": "robot"},
        {"params": p[3] + [0], "objective": 0.9, "status": "ok"},          # another space's vector
        {"params": p[3], "objective": 0.2, "status": "ok", "phase": "confirm"}])
    prior = load_prior_trials([d], "fear", ROBOT.sha256, SPACE, SETTINGS)
    assert prior.xs == [p[0], p[3]] and prior.ys == [0.3, 0.2]
    assert prior.hidden == [p[1]]
    assert prior.record()["runs"][0] == {"dir": d, "used": 2, "outside_space": 1}
    other = make_run(tmp_path, "fear_other", sha="f" * 64)
    with pytest.raises(ValueError, match="robot file hash"):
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
