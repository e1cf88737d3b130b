"""objective preference and preference_blend: a run on the stand-in robot whose raters choose between faces."""

import os
import threading
import time

import pytest
import yaml

from borfeo_ros.emotions import EMOTIONS
from borfeo_ros.run.compared_scorer import ComparedScorer
from borfeo_ros.run.comparisons_collector import ComparisonCollector
from borfeo_ros.run.config import RunConfig
from borfeo_ros.run.loop import OptimizationRun, RunSettings
from borfeo_ros.run.preference_optimizer import PreferenceProposer, answers_of, blend_value, utility_unit
from borfeo_ros.run.runner import RunEvents, Runner
from borfeo_ros.run.trial_log import RunLog, read_trials
from rigs import AnalyticFace, InstantRobot
from test_run_loop import PEAK, ROBOT, SPACE
from test_run_runner import SCORER, library_at

SAD = EMOTIONS.index("sadness")
FACE = AnalyticFace(ROBOT, SPACE, PEAK)


def true_utility(values):
    """What the scripted raters judge by: the machine's sadness at the pose."""
    return float(FACE.scores_for(values)[SAD])


class ScriptedRaters(threading.Thread):
    """Answer every pair that opens by true_utility, each rater once, except the trials in `skip`."""

    def __init__(self, collector, run, raters=("R1", "R2"), skip=()):
        super().__init__(daemon=True)
        self.collector, self.run_, self.raters, self.skip = collector, run, raters, set(skip)
        self.stop = threading.Event()

    def run(self):
        while not self.stop.is_set():
            snap = self.collector.snapshot()
            if snap["awaiting"] and snap["trial"] not in self.skip:
                trial, other = snap["trial"], snap["other"]
                values = self.run_.space.to_values(self.run_.trial_in_progress[1])
                earlier = self.run_.state.trials_by_index()[other]["values"]
                d = true_utility(values) - true_utility(earlier)
                choice = "tie" if abs(d) < 1e-3 else ("trial" if d > 0 else "other")
                for rater in self.raters:
                    if rater not in snap["raters"]:
                        self.collector.submit(trial, other, rater, choice)
            time.sleep(0.002)


def preference_run(tmp_path, n_trials, objective="preference", log=None, skip=(), timeout=None, weight=0.5,
                   proposer=None):
    robot = InstantRobot(ROBOT.neutral)
    collector = ComparisonCollector()
    settings = RunSettings(emotion="sadness", n_trials=n_trials, objective=objective, settle=0.0,
                           robot_retry_wait=0.0)
    proposer = proposer or PreferenceProposer(SPACE, "sadness", objective, weight=weight, seed=0,
                                              n_random=40, n_local=40)
    log = log or RunLog.open_new(str(tmp_path), "sadness", {"emotion": "sadness", "objective": objective})
    holder = {}
    scorer = ComparedScorer(collector, FACE(robot), proposer, log, "sadness", objective, min_raters=2,
                            timeout=timeout, trial=lambda: holder["run"].trial_in_progress,
                            images=lambda j: holder["run"].state.trials_by_index()[j]["image"])
    run = OptimizationRun(settings, SPACE, proposer, robot, scorer, log, ROBOT.neutral)
    holder["run"] = run
    raters = ScriptedRaters(collector, run, skip=skip)
    raters.start()
    return run, log, raters, proposer


def spend(run, raters):
    try:
        return run.run()
    finally:
        raters.stop.set()


def test_every_trial_is_compared_with_one_earlier_trial_and_the_log_holds_every_answer(tmp_path):
    run, log, raters, proposer = preference_run(tmp_path, 7)
    spend(run, raters)
    trials, problem = read_trials(log.run_dir)
    assert problem is None and [t["index"] for t in trials] == list(range(7))
    assert trials[0]["comparisons"] == [] and trials[0]["partner"] is None
    assert trials[0]["objective"] == 0.0 and trials[0]["preference"]["n_comparisons"] == 0
    for t in trials[1:]:
        assert t["status"] == "ok" and 0 <= t["partner"] < t["index"]
        assert [(c["trial"], c["other"], c["rater"]) for c in t["comparisons"]] == [
            (t["index"], t["partner"], "R1"), (t["index"], t["partner"], "R2")]
        assert {c["choice"] for c in t["comparisons"]} <= {"trial", "other", "tie"}
        assert all(c["time"].endswith("Z") for c in t["comparisons"])
        # the objective is the trial's posterior utility when it was told, fitted to every answer so far
        assert t["objective"] == t["preference"]["utility"]
        assert t["preference"]["n_comparisons"] == 2 * t["index"]
    # the photo is saved once, early (the raters saw it from the run directory), under the trial's name
    assert sorted(os.listdir(os.path.join(log.run_dir, "images"))) == ["trial_%04d.png" % i for i in range(7)]
    assert [t["image"] for t in trials] == ["images/trial_%04d.png" % i for i in range(7)]
    assert proposer.comparisons == answers_of(trials)
    # the final incumbent is among the best two compared faces by the raters' own utility
    best = proposer.incumbent()
    truth = {t["index"]: true_utility(t["values"]) for t in trials}
    assert best["trial"] in sorted(truth, key=truth.get)[-2:]
    assert best["n_comparisons"] == 12 and best["utility"] == max(proposer.utilities().values())


def test_a_resumed_run_rebuilds_the_same_model_from_the_log_and_goes_on(tmp_path):
    run, log, raters, first = preference_run(tmp_path, 4)
    spend(run, raters)
    earlier, _ = read_trials(log.run_dir)
    rebuilt = PreferenceProposer(SPACE, "sadness", seed=1, n_random=40, n_local=40)
    resumed, log2, raters2, _ = preference_run(tmp_path, 6, log=RunLog(log.run_dir), proposer=rebuilt)
    resumed.restore(earlier)
    assert rebuilt.comparisons == first.comparisons and rebuilt.trials == first.trials
    assert rebuilt.utilities() == pytest.approx(first.utilities())
    spend(resumed, raters2)
    trials, _ = read_trials(log.run_dir)
    assert [t["index"] for t in trials] == list(range(6))
    assert all(len(t["comparisons"]) == 2 for t in trials[4:]) and rebuilt.comparisons == answers_of(trials)


def test_a_pair_nobody_answered_in_time_is_a_failed_trial_that_is_not_told(tmp_path):
    run, log, raters, proposer = preference_run(tmp_path, 4, skip={2}, timeout=0.3)
    spend(run, raters)
    trials, _ = read_trials(log.run_dir)
    failed = trials[2]
    assert failed["status"] == "failed" and failed["failure_cause"] == "rating"
    assert "too few comparisons" in failed["failure"] and failed["comparisons"] == []
    assert failed["image"] == "images/trial_0002.png" and failed["face_found"]
    assert os.path.exists(os.path.join(log.run_dir, failed["image"]))
    assert failed["scores"]["sadness"] > 0          # the machine's scores are kept
    assert 2 not in proposer.trials and trials[3]["partner"] != 2
    assert [t["status"] for t in trials] == ["ok", "ok", "failed", "ok"]


def test_preference_blend_values_a_trial_by_the_machine_score_and_the_utility_on_its_scale(tmp_path):
    assert utility_unit(0.0) == 0.5 and utility_unit(-8.0) < 1e-6 and utility_unit(8.0) > 1 - 1e-6
    assert blend_value(0.2, 0.0, 0.5) == pytest.approx(0.35)
    assert blend_value(0.2, 3.0, 0.0) == pytest.approx(0.2)
    run, log, raters, proposer = preference_run(tmp_path, 4, objective="preference_blend", weight=0.25)
    spend(run, raters)
    trials, _ = read_trials(log.run_dir)
    for t in trials:
        part = t["preference"]
        assert part["machine"] == pytest.approx(t["scores"]["sadness"]) and part["weight"] == 0.25
        assert t["objective"] == pytest.approx(0.75 * part["machine"] + 0.25 * utility_unit(part["utility"]))
    best = proposer.incumbent()
    values = {k: proposer.value_of(k) for k in proposer.compared()}
    assert best["objective"] == max(values.values()) and best["trial"] in values


def test_the_proposer_refuses_a_setting_it_cannot_run():
    for kwargs, words in [({"objective": "human"}, "objective"), ({"partner": "best"}, "preference_partner"),
                          ({"weight": 1.5}, "preference_weight")]:
        with pytest.raises(ValueError, match=words):
            PreferenceProposer(SPACE, "sadness", **kwargs)


class AnswerEveryPair(threading.Thread):
    """Rater R1 answers every pair that opens with `choose(snapshot)`."""

    def __init__(self, collector, choose):
        super().__init__(daemon=True)
        self.collector, self.choose = collector, choose
        self.stop = threading.Event()

    def run(self):
        while not self.stop.is_set():
            snap = self.collector.snapshot()
            if snap["awaiting"] and not snap["raters"]:
                assert os.path.isfile(os.path.join(self.run_dir, snap["trial_image"]))
                assert os.path.isfile(os.path.join(self.run_dir, snap["other_image"]))
                self.collector.submit(snap["trial"], snap["other"], "R1", self.choose(snap))
            time.sleep(0.002)


def runner_preference_run(root, n_trials, choose, **settings):
    """A Runner's preference run of `n_trials` on the analytic face, every pair answered by R1 with
    `choose(snapshot)`; its RunResult."""
    runner = Runner(RunConfig(settle=0.0, robot_retry_wait=0.0, n_trials=n_trials, objective="preference",
                              **settings), ROBOT, str(root), library_at)
    plan = runner.prepare("sadness")
    assert plan.cfg.confirm_trials() == 0 and not plan.prior
    collector = ComparisonCollector()
    rater = AnswerEveryPair(collector, choose)
    events = RunEvents()

    def running(run_dir, trials_done=0):
        rater.run_dir = run_dir
        rater.start()

    events.running = running
    robot = InstantRobot(ROBOT.neutral)
    try:
        return runner.run(plan, robot, FACE(robot), comparisons=collector, scorer=SCORER, events=events)
    finally:
        rater.stop.set()


def test_a_runner_s_preference_run_keeps_the_final_incumbent_as_its_best(tmp_path):
    result = runner_preference_run(tmp_path, 5, lambda snap: "other")   # the earlier face always looks sadder
    assert result.outcome == "done"
    trials, _ = read_trials(result.run_dir)
    assert [len(t["comparisons"]) for t in trials] == [0, 1, 1, 1, 1]
    best = result.best
    assert best["index"] == 0 and best["rule"]["rule"] == "preference_incumbent"
    assert best["rule"]["n_comparisons"] == 4 and best["objective"] == best["rule"]["refitted_objective"]
    # the runners-up are ranked by their utility refitted to every answer, not by the one logged when told
    assert best["observed_objective"] == best["objective"] != trials[0]["objective"]
    ranked = [t["objective"] for t in best["top_k"]]
    assert ranked == sorted(ranked, reverse=True) and len(ranked) > 1
    assert result.best_trial["index"] == 0 and result.saved == [] and "utility" in result.why
    with open(os.path.join(result.run_dir, "best.yaml")) as f:
        assert yaml.safe_load(f)["rule"]["utility"] == best["rule"]["utility"]
