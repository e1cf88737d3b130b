"""objective human in the real OptimizationRun (no ROS): ratings in the record, a timeout, resume."""

import dataclasses
import os
import threading
import time

import pytest

from borfeo_ros.run.loop import OptimizationRun, RunSettings
from borfeo_ros.run.optimizer import ExpressionOptimizer
from borfeo_ros.run.ratings_collector import RatedScorer, RatingCollector
from borfeo_ros.run.trial_log import RunLog, read_trials
from rigs import AnalyticFace, InstantRobot
from test_run_loop import PEAK, ROBOT, SPACE


class ScriptedRater(threading.Thread):
    """Rates every trial that opens, 1 + round(6 * the machine's sadness), except `skip`."""

    def __init__(self, collector, face, robot, skip=()):
        super().__init__(daemon=True)
        self.collector, self.face, self.robot, self.skip = collector, face, robot, set(skip)
        self.given = {}
        self.stop = threading.Event()

    def run(self):
        while not self.stop.is_set():
            snap = self.collector.snapshot()
            trial = snap.get("trial")
            if snap["awaiting"] and trial not in self.given and trial not in self.skip:
                value = 1 + int(round(6 * self.face.scores_for(self.robot.pose)[4]))
                self.collector.submit(trial, "R1", {"sadness": value})
                self.given[trial] = value
            time.sleep(0.002)


def human_run(tmp_path, n_trials, log=None, skip=(), timeout=None):
    robot = InstantRobot(ROBOT.neutral)
    face = AnalyticFace(ROBOT, SPACE, PEAK)
    collector = RatingCollector()
    settings = RunSettings(emotion="sadness", n_trials=n_trials, settle=0.0, robot_retry_wait=0.0)
    opt = ExpressionOptimizer(SPACE, n_initial=4, seed=0)
    log = log or RunLog.open_new(str(tmp_path), "sadness", {"emotion": "sadness", "objective": "human"})
    holder = {}
    scorer = RatedScorer(collector, face(robot), "sadness", timeout=timeout,
                         trial_index=lambda: len(holder["run"].state.trials))
    run = OptimizationRun(settings, SPACE, opt, robot, scorer, log, ROBOT.neutral)
    holder["run"] = run
    rater = ScriptedRater(collector, face, robot, skip)
    rater.start()
    return run, log, rater


def test_the_trial_record_holds_the_ratings_and_the_objective_is_the_mapped_rating(tmp_path):
    run, log, rater = human_run(tmp_path, 6)
    try:
        run.run()
    finally:
        rater.stop.set()
    trials, problem = read_trials(log.run_dir)
    assert problem is None and [t["index"] for t in trials] == list(range(6))
    for t in trials:
        value = rater.given[t["index"]]
        assert [(r["rater"], r["ratings"]) for r in t["ratings"]] == [("R1", {"sadness": value})]
        assert t["objective"] == pytest.approx((value - 1) / 6.0)
        assert t["human"]["summary"]["sadness"]["mean"] == value
        assert t["machine"]["face_found"] and 0 < t["machine"]["scores"]["sadness"] < 1
    assert run.optimizer.n_told == 6


def test_a_timed_out_trial_fails_untold_and_a_resumed_human_run_goes_on(tmp_path):
    # the rating window must be wide enough for the scripted rater on a loaded CI machine
    run, log, rater = human_run(tmp_path, 5, skip={2}, timeout=1.0)
    try:
        run.run()
    finally:
        rater.stop.set()
    trials = read_trials(log.run_dir)[0]
    assert [t["status"] for t in trials] == ["ok", "ok", "failed", "ok", "ok"]
    assert "0 of 1 raters rated trial 2 within 1 s" in trials[2]["failure"]
    # Its own cause, and nothing the face showed is lost: the frame and the machine's scores.
    assert trials[2]["failure_cause"] == "rating" and trials[2]["face_found"]
    assert trials[2]["image"] and os.path.isfile(os.path.join(log.run_dir, trials[2]["image"]))
    assert trials[2]["machine"]["scores"] == trials[2]["scores"] and trials[2]["scores"]["sadness"] > 0
    assert trials[2]["objective"] is None and trials[2]["ratings"] == []
    assert run.optimizer.n_told == 4

    log2, _, earlier, _ = RunLog.resume(log.run_dir)
    run2, _, rater2 = human_run(tmp_path, 8, log=log2)
    run2.restore(earlier)
    assert run2.optimizer.n_told == 4
    try:
        run2.run()
    finally:
        rater2.stop.set()
    final = read_trials(log.run_dir)[0]
    assert [t["index"] for t in final] == list(range(8))
    assert sorted(rater2.given) == [5, 6, 7]       # only the new trials were asked about
    assert all(t["ratings"][0]["ratings"]["sadness"] == rater2.given[t["index"]] for t in final[5:])


def test_the_report_shows_the_ratings_beside_the_machine_score(tmp_path):
    """A human run's report: mean and spread per trial, machine vs human per trial."""
    from borfeo_ros.analysis.reports.report import write_report
    run, log, rater = human_run(tmp_path, 5)
    try:
        run.run()
    finally:
        rater.stop.set()
    with open(os.path.join(log.run_dir, "run.yaml"), "w") as f:
        f.write("emotion: sadness\nobjective: human\nrobot: {name: nikola}\n")
    res = write_report([log.run_dir], str(tmp_path / "report"), with_model=False)
    with open(res.run_pages[log.run_dir]) as f:
        html = f.read()
    assert "People's ratings" in html and "mean rating" in html
    for index, value in rater.given.items():
        assert "<td>%d</td>" % index in html and "%.2f" % value in html


def test_a_rated_trial_the_camera_did_not_see_move_fails_and_is_not_told(tmp_path):
    """People's ratings do not stand in for the camera's check: a frozen face (its locked
    crop as at neutral after a large move) fails the trial however it was rated."""
    robot = InstantRobot(ROBOT.neutral)
    face = AnalyticFace(ROBOT, SPACE, PEAK)
    machine = face(robot)
    collector = RatingCollector()
    settings = RunSettings(emotion="sadness", n_trials=2, settle=0.0, robot_retry_wait=0.0)
    opt = ExpressionOptimizer(SPACE, n_initial=4, seed=0)
    log = RunLog.open_new(str(tmp_path), "sadness", {"emotion": "sadness", "objective": "human"})
    holder = {}
    frozen = lambda not_before: dataclasses.replace(machine(not_before), change_from_neutral=0.0)  # noqa: E731
    scorer = RatedScorer(collector, frozen, "sadness", trial_index=lambda: len(holder["run"].state.trials))
    run = OptimizationRun(settings, SPACE, opt, robot, scorer, log, ROBOT.neutral)
    holder["run"] = run
    rater = ScriptedRater(collector, face, robot)
    rater.start()
    try:
        run.run()
    finally:
        rater.stop.set()
    trials, _ = read_trials(log.run_dir)
    moved = [t for t in trials if sum(abs(v - n) for v, n in zip(t["values"], ROBOT.neutral)) >= 255]
    assert moved, "no trial moved far enough for the camera check"
    for t in moved:
        assert (t["status"], t["failure_cause"]) == ("failed", "robot") and "camera saw no change" in t["failure"]
        assert t["objective"] is None
    assert run.optimizer.n_told == len(trials) - len(moved)
