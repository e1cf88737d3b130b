"""Confirmation at the end of a run (confirm.py): which candidates are
re-filmed, which one is kept, and what is recorded about the choice."""
import numpy as np
import pytest

from borfeo_ros.robot.robot_file import load_robot
from borfeo_ros.robot.space import ParameterSpace
from borfeo_ros.run.confirm import RULE_CONFIRMED, RULE_OBSERVED, best_rule_record, choose_confirmed, confirm_candidates
from borfeo_ros.run.optimizer import ExpressionOptimizer
from helpers import NIKOLA


def trial(params, objective, status="ok", phase="model"):
    return {"params": list(params), "objective": objective, "status": status, "phase": phase}


def test_candidates_follow_the_posterior_mean_not_the_luckiest_frame():
    trials = [trial([0], 0.9), trial([1], 0.5), trial([2], 0.46), trial([3], 0.1),
              trial([4], None, status="failed")]
    means = {0: 0.2, 1: 0.6, 2: 0.55, 3: 0.3}      # [0] got a lucky frame
    got = confirm_candidates(trials, 2, lambda pts: [means[p[0]] for p in pts])
    assert got == [[1], [2]]
    # without a model: by observed value, a pose filmed twice by its mean
    trials.append(trial([0], 0.0))
    assert confirm_candidates(trials, 2, lambda pts: None) == [[1], [2]]
    assert confirm_candidates(trials, 3) == [[1], [2], [0]]   # [0]: (0.9 + 0.0) / 2
    assert confirm_candidates(trials, 0) == []
    assert confirm_candidates([], 3) == []
    assert len(confirm_candidates(trials, 10)) == 4          # distinct poses only, failed ones left out
    with pytest.raises(ValueError):
        confirm_candidates(trials, -1)
    with pytest.raises(ValueError):
        confirm_candidates(trials, 2, lambda pts: [0.0])


def test_the_best_refilmed_mean_is_kept_and_failed_refilms_do_not_count():
    refilms = [trial([1], 0.30, phase="confirm"), trial([2], 0.50, phase="confirm"),
               trial([2], 0.10, phase="confirm"), trial([3], 0.35, phase="confirm"),
               trial([4], None, status="failed", phase="confirm")]
    params, mean, n = choose_confirmed(refilms)
    assert params == [3] and mean == pytest.approx(0.35) and n == 1
    assert choose_confirmed([trial([4], None, status="failed")]) is None
    assert choose_confirmed([]) is None


def test_rule_record():
    rec = best_rule_record(RULE_CONFIRMED, k=3, refilmed_mean=0.4, n_frames=1)
    assert rec == {"rule": "confirmed", "confirm_top": 3, "refilmed_mean": 0.4, "refilmed_trials": 1}
    assert best_rule_record(RULE_OBSERVED) == {"rule": "observed"}
    with pytest.raises(ValueError):
        best_rule_record(RULE_CONFIRMED, k=3)
    with pytest.raises(ValueError):
        best_rule_record("luck")


@pytest.mark.slow
@pytest.mark.parametrize("gp_prior", ["none", "dim_scaled"])
def test_candidates_from_a_real_model_prefer_the_region_the_data_support(gp_prior):
    # A smooth bump in dimension 0 with one outlier frame far from it: the
    # model's mean ranks the bump's poses above the outlier.
    space = ParameterSpace(load_robot(NIKOLA), "symmetric", "signed")
    opt = ExpressionOptimizer(space, n_initial=12, seed=2, gp_prior=gp_prior)
    lo, hi = space.bounds[0]
    rng = np.random.default_rng(1)
    trials = []
    for _i in range(24):
        x, _ = opt.ask()
        u = (x[0] - lo) / float(hi - lo)
        y = float(np.exp(-8 * (u - 0.8) ** 2) * 0.5 + rng.normal(0, 0.02))
        trials.append(trial(x, y))
        opt.tell(x, y)
    far = min(trials, key=lambda t: t["params"][0])
    far["objective"] = 0.95                       # one lucky frame, told as such
    opt.tell(far["params"], 0.95)                  # (a second observation of it)
    trials.append(trial(far["params"], 0.95))
    got = confirm_candidates(trials, 3, opt.posterior_mean)
    assert len(got) == 3
    assert far["params"] not in got
    assert all((g[0] - lo) / float(hi - lo) > 0.4 for g in got)


def test_the_run_loop_spends_its_last_trials_re_filming_the_model_s_best(tmp_path, monkeypatch):
    from borfeo_ros.run.loop import OptimizationRun, RunSettings
    from borfeo_ros.run.trial_log import RunLog, read_trials
    from rigs import AnalyticFace, InstantRobot
    robot_file = load_robot(NIKOLA)
    space = ParameterSpace(robot_file, "symmetric")
    robot = InstantRobot(robot_file.neutral)
    face = AnalyticFace(robot_file, space, [40, 100, -150, 180, 200, 60, -200, 30, 0, 90, 50, 20])
    settings = RunSettings(emotion="sadness", n_trials=16, settle=0.0, robot_retry_wait=0.0, confirm_top=3)
    opt = ExpressionOptimizer(space, n_initial=8, seed=0)
    log = RunLog.open_new(str(tmp_path), "sadness", {"emotion": "sadness"})
    run = OptimizationRun(settings, space, opt, robot, face(robot), log, robot_file.neutral)
    seen = {}

    def spy(trials, k, mean=None):
        got = confirm_candidates(trials, k, mean)
        seen["plan"], seen["n_before"] = got, len(trials)
        return got

    import borfeo_ros.run.loop as rl
    monkeypatch.setattr(rl, "confirm_candidates", spy)
    run.run()
    trials, _ = read_trials(log.run_dir)
    assert [t["phase"] for t in trials[-3:]] == ["confirm"] * 3
    assert all(t["phase"] != "confirm" for t in trials[:-3]) and len(trials) == 16
    assert seen["n_before"] == 13 and [t["params"] for t in trials[-3:]] == seen["plan"]
    assert all(p in [t["params"] for t in trials[:-3]] for p in seen["plan"])   # re-films, not new poses
    record, rule = run.confirmed_best()
    assert record["phase"] == "confirm" and rule["rule"] == "confirmed" and rule["confirm_top"] == 3
    assert rule["refilmed_mean"] == max(t["objective"] for t in trials[-3:])
    # best.yaml: the confirmed pose, valued at its re-filmed mean, and the rule that chose it.
    from borfeo_ros.run.results import best_record
    best = best_record(trials, "sadness", top_k=3, min_distance=10.0, chosen=(record, rule))
    assert best["values"] == record["values"] and best["objective"] == rule["refilmed_mean"]
    assert best["rule"]["rule"] == "confirmed" and best["top_k"][0]["objective"] == rule["refilmed_mean"]
    assert all(t["index"] != record["index"] for t in best["top_k"][1:])
    from borfeo_ros.run.results import summary_text
    assert "(confirmed: re-filmed mean over 1 trial, of the 3 best candidates" in summary_text(
        trials, best, "sadness", 1.0, "minixception")
    observed = best_record(trials, "sadness", top_k=3, min_distance=10.0)
    assert observed["rule"] == {"rule": "observed"}
    assert observed["objective"] == max(t["objective"] for t in trials if t["status"] == "ok")
    with pytest.raises(ValueError):
        RunSettings(emotion="sadness", n_trials=3, confirm_top=3)
