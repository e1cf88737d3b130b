"""The optimization loop without ROS, on the real scikit-optimize."""
import json
import os

import numpy as np
import pytest

from borfeo_ros.robot.expressions import ExpressionLibrary
from borfeo_ros.robot.robot_file import load_robot
from borfeo_ros.robot.space import ParameterSpace
from borfeo_ros.run.loop import OptimizationRun, RunAborted, RunSettings
from borfeo_ros.run.optimizer import ExpressionOptimizer
from borfeo_ros.run.ports import (
    FaceTaken,
    RobotFault,
    RobotShutdown,
    RobotUnavailable,
    RunCancelled,
    Score,
    TrialInvalid,
)
from borfeo_ros.run.results import best_record
from borfeo_ros.run.trial_log import RunLog, read_trials
from helpers import EXPRESSIONS, NIKOLA
from rigs import AnalyticFace, InstantRobot

ROBOT = load_robot(NIKOLA)
SPACE = ParameterSpace(ROBOT, "symmetric")
PEAK = [40, 100, -150, 180, 200, 60, -200, 30, 0, 90, 50, 20]


def make_run(tmp_path, n_trials, seed=0, seeds=(), face=None, robot=None, log=None, **kw):
    robot = robot or InstantRobot(ROBOT.neutral)
    face = face or AnalyticFace(ROBOT, SPACE, PEAK)
    settings = RunSettings(emotion="sadness", n_trials=n_trials, settle=0.0, robot_retry_wait=0.0, **kw)
    opt = ExpressionOptimizer(SPACE, n_initial=10, seed=seed, n_seeds=len(seeds))
    log = log or RunLog.open_new(str(tmp_path), "sadness", {"emotion": "sadness", "seed": seed})
    return OptimizationRun(settings, SPACE, opt, robot, face(robot), log, ROBOT.neutral, seeds=seeds), log, robot


@pytest.mark.slow
def test_gp_beats_its_initial_points_on_an_analytic_face(tmp_path):
    run, log, _ = make_run(tmp_path, 30)
    state = run.run()
    trials, problem = read_trials(log.run_dir)
    assert problem is None and len(trials) == 30
    assert [t["phase"] for t in trials[:10]] == ["initial"] * 10
    assert all(t["phase"] == "model" for t in trials[10:])
    initial_best = max(t["objective"] for t in trials[:10])
    assert state.best_objective > initial_best + 0.05
    # Every trial is self-describing and its image is on disk.
    t = trials[-1]
    assert len(t["values"]) == 35 and set(t["scores"]) >= {"sadness", "neutral"}
    assert os.path.getsize(os.path.join(log.run_dir, t["image"])) > 0
    assert SPACE.to_values(t["params"]) == t["values"]


@pytest.mark.slow
def test_no_proposal_is_evaluated_twice(tmp_path):
    run, log, robot = make_run(tmp_path, 25)
    run.run()
    points = [tuple(t["params"]) for t in read_trials(log.run_dir)[0]]
    assert len(points) == len(set(points))


def test_seeds_go_first_and_the_prototype_is_reported(tmp_path):
    lib = ExpressionLibrary(ROBOT, EXPRESSIONS)
    run, log, _ = make_run(tmp_path, 12, seeds=[("prototype", lib.get("prototype_sadness"))])
    run.run()
    trials = read_trials(log.run_dir)[0]
    assert trials[0]["phase"] == "seed" and trials[0]["seed"] == "prototype"
    assert trials[0]["values"] == lib.get("prototype_sadness")
    assert [t["phase"] for t in trials[1:11]] == ["initial"] * 10
    rec = best_record(trials, "sadness", top_k=3, min_distance=60)
    assert rec["prototype"]["index"] == 0 and len(rec["top_k"]) <= 3


def test_a_failed_score_is_recorded_and_never_told(tmp_path):
    face = AnalyticFace(ROBOT, SPACE, PEAK, fail={3, 4, 5})   # trial 2: all 3 attempts fail
    run, log, _ = make_run(tmp_path, 6, face=face, score_retries=2)
    run.run()
    trials = read_trials(log.run_dir)[0]
    failed = [t for t in trials if t["status"] == "failed"]
    assert len(failed) == 1 and failed[0]["objective"] is None and "scorer unavailable" in failed[0]["failure"]
    assert run.optimizer.n_told == 5


def test_robot_that_stops_answering_ends_the_run_cleanly(tmp_path):
    run, log, _ = make_run(tmp_path, 10, robot=InstantRobot(ROBOT.neutral, fail_after=4), robot_retries=1)
    with pytest.raises(RobotUnavailable):
        run.run()
    trials = read_trials(log.run_dir)[0]
    # The trial in flight is on disk as a robot failure, never as a good-looking trial.
    assert len(trials) == 5 and all(t["status"] == "ok" for t in trials[:4])
    last = trials[4]
    assert last["status"] == "failed" and last["failure_cause"] == "robot"
    assert "stopped answering" in last["failure"] and last["objective"] is None and last["measured"] is None


def test_resume_after_a_torn_line_loses_and_repeats_nothing(tmp_path):
    run, log, _ = make_run(tmp_path, 8)
    run.run()
    with open(log.path, "a") as f:
        f.write('{"index": 8, "phase": "mod')          # a crash mid-write
    log2, config, trials, problem = RunLog.resume(log.run_dir)
    assert "half-written" in problem and len(trials) == 8
    run2, _, _ = make_run(tmp_path, 14, log=log2)
    run2.restore(trials)
    assert run2.optimizer.n_told == 8
    run2.run()
    final = read_trials(log.run_dir)[0]
    assert [t["index"] for t in final] == list(range(14))
    assert len({tuple(t["params"]) for t in final}) == 14
    with open(log.path) as f:
        assert all(json.loads(line) for line in f)


def test_a_run_of_failures_ends_the_run(tmp_path):
    face = AnalyticFace(ROBOT, SPACE, PEAK, fail=set(range(4, 100)))
    run, log, _ = make_run(tmp_path, 20, face=face, score_retries=0, max_consecutive_failures=3)
    with pytest.raises(RunAborted, match="3 trials in a row failed"):
        run.run()
    trials = read_trials(log.run_dir)[0]
    assert [t["status"] for t in trials] == ["ok"] * 3 + ["failed"] * 3


@pytest.mark.slow
def test_the_loop_on_the_simulated_face_and_the_real_scorer(tmp_path):
    """A short run on real objectives: the rendered face, scored by mini-Xception."""
    import cv2

    from borfeo_ros.scoring import make_backend
    from borfeo_ros.simface import FaceRenderer
    from borfeo_ros.simface.rig import InProcessRig

    face = FaceRenderer(ROBOT, noise=2.0)
    rig = InProcessRig(ROBOT, face.render, make_backend("minixception"))
    settings = RunSettings(emotion="surprise", n_trials=8, settle=0.0)
    log = RunLog.open_new(str(tmp_path), "surprise", {"emotion": "surprise"})
    lib = ExpressionLibrary(ROBOT, EXPRESSIONS)
    run = OptimizationRun(settings, SPACE, ExpressionOptimizer(SPACE, n_initial=4, seed=0, n_seeds=1),
                          rig, rig.score, log, ROBOT.neutral,
                          seeds=[("prototype", lib.get("prototype_surprise_open"))])
    state = run.run()
    trials = read_trials(log.run_dir)[0]
    assert len(trials) == 8 and len(rig.moves) == 8
    ok = [t for t in trials if t["status"] == "ok"]
    assert ok, "the scorer found no face in any rendered frame"
    for t in ok:
        assert sum(t["scores"].values()) == pytest.approx(1.0, abs=1e-4)
        assert t["objective"] == pytest.approx(t["scores"]["surprise"])
        img = cv2.imread(os.path.join(log.run_dir, t["image"]))
        assert img.shape == (480, 640, 3)
    # The mouth-open surprise prototype reads as surprise (docs/simface.md), so
    # the seed trial must score well above a neutral face.
    neutral = rig.backend.score(face.render(ROBOT.neutral, seed=0)).scores[5]
    assert trials[0]["objective"] > neutral + 0.1
    assert state.best_objective >= trials[0]["objective"]



def jaw_wide(values):
    """The analytic face 'hides' from the detector when the jaw (x32) is wide open."""
    return values[31] > 55


@pytest.mark.slow
def test_a_pose_that_hides_the_face_is_told_as_bad_and_the_run_goes_on(tmp_path):
    face = AnalyticFace(ROBOT, SPACE, PEAK, hides=jaw_wide)
    run, log, _ = make_run(tmp_path, 30, face=face, score_retries=0)
    run.run()
    trials = read_trials(log.run_dir)[0]
    hidden = [t for t in trials if t["status"] == "failed"]
    assert len(trials) == 30 and hidden, "no pose hid the face: the test's region is wrong"
    assert all(t["failure_cause"] == "pose" and "found at neutral" in t["failure"] for t in hidden)
    assert all(t["values"][31] > 55 for t in hidden)
    assert run.optimizer.n_told == 30          # hidden poses are told too (as the worst value)
    # Told, the model moves away: after its first few model-guided trials
    # (which may still probe the region) the face stays in view.
    model = [t for t in trials if t["phase"] == "model"]
    assert sum(t["status"] == "ok" for t in model) > 0.5 * len(model)
    assert sum(t["status"] == "ok" for t in model[-10:]) >= 9


@pytest.mark.slow
def test_without_the_telling_a_hidden_face_region_keeps_attracting_the_optimizer():
    """Why hidden poses are told: marked failed only, the GP proposes the same region again."""
    found_far = {}
    for how in ("mark_failed", "mark_face_hidden"):
        opt = ExpressionOptimizer(SPACE, n_initial=10, seed=3)
        face = AnalyticFace(ROBOT, SPACE, PEAK)
        for _ in range(15):
            x, _ = opt.ask()
            opt.tell(x, float(face.scores_for(SPACE.to_values(x))[4]))
        x, _ = opt.ask()
        getattr(opt, how)(x)
        nxt, _ = opt.ask()
        spans = [hi - lo for lo, hi in SPACE.bounds]
        found_far[how] = max(abs(a - b) / s for a, b, s in zip(x, nxt, spans))
    assert found_far["mark_failed"] <= 0.02          # a neighbour of the same proposal
    assert found_far["mark_face_hidden"] > 0.05      # somewhere else


def test_a_face_lost_at_neutral_too_is_a_setup_failure_and_ends_the_run(tmp_path):
    face = AnalyticFace(ROBOT, SPACE, PEAK, blind_from=5)
    run, log, _ = make_run(tmp_path, 20, face=face, score_retries=0, max_consecutive_failures=3)
    with pytest.raises(RunAborted, match="3 trials in a row failed"):
        run.run()
    failed = [t for t in read_trials(log.run_dir)[0] if t["status"] == "failed"]
    assert len(failed) == 3 and all(t["failure_cause"] == "setup" for t in failed)
    assert run.optimizer.n_told == 4


def test_a_camera_that_loses_every_expression_ends_the_run_with_a_framing_hint(tmp_path):
    face = AnalyticFace(ROBOT, SPACE, PEAK, hides=lambda values: True)
    run, log, _ = make_run(tmp_path, 30, face=face, score_retries=0, max_consecutive_hidden_faces=6)
    with pytest.raises(RunAborted, match="lost at 6 poses in a row.*frames the whole face"):
        run.run()
    assert len(read_trials(log.run_dir)[0]) == 6


@pytest.mark.slow
def test_resume_tells_hidden_poses_again(tmp_path):
    face = AnalyticFace(ROBOT, SPACE, PEAK, hides=jaw_wide)
    run, log, _ = make_run(tmp_path, 16, face=face, score_retries=0)
    run.run()
    trials = read_trials(log.run_dir)[0]
    n_hidden = sum(t["failure_cause"] == "pose" for t in trials)
    assert n_hidden > 0
    log2, _, trials2, _ = RunLog.resume(log.run_dir)
    run2, _, _ = make_run(tmp_path, 20, face=face, log=log2, score_retries=0)
    run2.restore(trials2)
    assert run2.optimizer.n_told == 16
    run2.run()
    final = read_trials(log.run_dir)[0]
    assert len({tuple(t["params"]) for t in final}) == 20


def test_a_trial_records_where_the_scoring_time_went(tmp_path):
    """The in-process rig reports render (capture) and scoring (inference) time, as scorer_node does."""
    from borfeo_ros.scoring import make_backend
    from borfeo_ros.simface import FaceRenderer
    from borfeo_ros.simface.rig import InProcessRig

    rig = InProcessRig(ROBOT, FaceRenderer(ROBOT).render, make_backend("minixception"), n_frames=2)
    log = RunLog.open_new(str(tmp_path), "sadness", {"emotion": "sadness"})
    run = OptimizationRun(RunSettings(emotion="sadness", n_trials=2, settle=0.0), SPACE,
                          ExpressionOptimizer(SPACE, n_initial=2, seed=0), rig, rig.score, log, ROBOT.neutral)
    run.run()
    for t in read_trials(log.run_dir)[0]:
        tm = t["timings"]
        assert tm["capture"] > 0 and tm["inference"] > 0
        assert tm["capture"] + tm["inference"] <= tm["score"]


def test_a_retry_after_no_face_asks_for_newer_frames(tmp_path):
    """Scoring the same buffered frames again could not find the face either."""
    asked = []

    def camera_scorer(not_before):
        asked.append(not_before)
        stamp = not_before + 0.1           # the first frame after not_before
        found = len(asked) % 3 == 0          # the face shows on every third look
        return Score(np.full(7, 1 / 7.0), found, None, "test", frame_stamp=stamp)

    settings = RunSettings(emotion="sadness", n_trials=1, settle=0.0, score_retries=2)
    log = RunLog.open_new(str(tmp_path), "sadness", {"emotion": "sadness"})
    run = OptimizationRun(settings, SPACE, ExpressionOptimizer(SPACE, n_initial=2, seed=0),
                          InstantRobot(ROBOT.neutral), camera_scorer, log, ROBOT.neutral)
    run.run()
    assert read_trials(log.run_dir)[0][0]["status"] == "ok"
    assert len(asked) == 3 and asked[0] < asked[1] < asked[2]
    assert asked[1] == pytest.approx(asked[0] + 0.1, abs=1e-5)


def test_a_robot_lost_during_the_look_at_neutral_keeps_the_trial(tmp_path):
    class RobotThatDiesOnTheWayBack(InstantRobot):
        def wait_idle(self):
            raise RobotUnavailable("controller stopped answering")

    face = AnalyticFace(ROBOT, SPACE, PEAK, hides=lambda values: True)
    run, log, _ = make_run(tmp_path, 5, face=face, robot=RobotThatDiesOnTheWayBack(ROBOT.neutral),
                           score_retries=0, robot_retries=0, return_to_neutral=False)
    with pytest.raises(RobotUnavailable):
        run.run()
    trials = read_trials(log.run_dir)[0]
    assert len(trials) == 1 and trials[0]["status"] == "failed" and trials[0]["failure_cause"] == "setup"


class ShutDownAfter(InstantRobot):
    """A node shutting down (Ctrl-C) after 3 moves: from then on the bridge cannot be asked,
    the first to find out being `call` (move: a trial's pose; start_move: its way back)."""

    def __init__(self, neutral, call, stop):
        super().__init__(neutral)
        self.call, self.stop = call, stop

    def _asked(self, call):
        if self.stop or (call == self.call and len(self.moves) >= 3):
            self.stop.append(True)
            raise RobotShutdown("shutting down: service unavailable")

    def move(self, values):
        self._asked("move")
        return super().move(values)

    def start_move(self, values):
        self._asked("start_move")
        super().start_move(values)


class Lines:
    def __init__(self):
        self.errors, self.infos = [], []

    def info(self, fmt, *args):
        self.infos.append(fmt % args)

    warning = info

    def error(self, fmt, *args):
        self.errors.append(fmt % args)


@pytest.mark.parametrize("call", ["move", "start_move"])
def test_ctrl_c_cancels_the_run_and_leaves_the_face_to_the_bridge_without_an_error(tmp_path, call):
    stop = []
    run, log, _ = make_run(tmp_path, 10, robot=ShutDownAfter(ROBOT.neutral, call, stop))
    run.should_stop, run.logger = (lambda: bool(stop)), Lines()
    with pytest.raises(RunCancelled):
        run.run()
    assert run.logger.errors == []
    assert "the bridge returns the face to neutral itself" in run.logger.infos[-1]


class FaceTakenBy(InstantRobot):
    """Ctrl-C while a trial is filmed: the bridge stops renewing the lease, so the face is lost."""

    def __init__(self, neutral, stop):
        super().__init__(neutral)
        self.stop = stop

    def verify(self, arrival, after=None):
        if len(self.moves) >= 3:
            self.stop.append(True)
            raise FaceTaken("the run lost the face: robot_bridge did not answer the renewal")
        return super().verify(arrival, after)


def test_ctrl_c_while_the_scorer_or_the_lease_goes_away_is_a_cancel_not_a_failure(tmp_path):
    stop = []
    run, log, _ = make_run(tmp_path, 10, robot=FaceTakenBy(ROBOT.neutral, stop))
    run.should_stop, run.logger = (lambda: bool(stop)), Lines()
    with pytest.raises(RunCancelled):
        run.run()
    assert run.logger.errors == []

    stop = []
    face = AnalyticFace(ROBOT, SPACE, PEAK, fail=range(4, 100))

    def score_until_stopped(robot):
        score = face(robot)

        def scored(not_before):
            if face.calls >= 3:
                stop.append(True)            # the Ctrl-C: from now on the scorer's service is gone
            return score(not_before)
        return scored
    run, log, _ = make_run(tmp_path / "b", 10, face=score_until_stopped)
    run.should_stop, run.logger = (lambda: bool(stop)), Lines()
    with pytest.raises(RunCancelled):
        run.run()
    assert run.logger.errors == [] and not [w for w in run.logger.infos if "scoring failed" in w]
    assert len(read_trials(log.run_dir)[0]) == 3          # the trial in flight is not written


class FaultOnce(InstantRobot):
    """A robot whose controller reports a fault on one move, cleared by the operator later."""

    def __init__(self, neutral, fault_on):
        super().__init__(neutral)
        self.fault_on, self.cleared = fault_on, 0

    def move(self, values):
        if len(self.moves) == self.fault_on:
            self.moves.append(None)
            raise RobotFault("controller reports an error: valve 7")
        return super().move(values)

    def wait_fault_cleared(self, should_stop):
        self.cleared += 1


def test_a_robot_fault_aborts_the_run_by_default_and_the_trial_is_a_robot_failure(tmp_path):
    run, log, _ = make_run(tmp_path, 8, robot=FaultOnce(ROBOT.neutral, 3))
    with pytest.raises(RobotFault):
        run.run()
    trials = read_trials(log.run_dir)[0]
    assert [t["status"] for t in trials] == ["ok"] * 3 + ["failed"]
    assert trials[-1]["failure_cause"] == "robot" and "valve 7" in trials[-1]["failure"]


def test_on_robot_fault_pause_waits_for_the_clear_and_goes_on(tmp_path):
    robot = FaultOnce(ROBOT.neutral, 3)
    run, log, _ = make_run(tmp_path, 8, robot=robot, on_robot_fault="pause")
    run.run()
    trials = read_trials(log.run_dir)[0]
    assert len(trials) == 8 and robot.cleared == 1
    assert trials[3]["failure_cause"] == "robot" and all(t["status"] == "ok" for t in trials[4:])


class FaultOnTheWayBack(FaultOnce):
    """The fault comes while the face returns to neutral after trial `fault_on`: no trial in flight."""

    def move(self, values):
        return InstantRobot.move(self, values)

    def wait_idle(self):
        if len(self.moves) == self.fault_on + 1 and not self.cleared:
            raise RobotFault("the face does not follow the commands: x10 reads 90")
        return super().wait_idle()


def test_a_fault_on_the_way_back_to_neutral_pauses_a_paused_run_between_trials(tmp_path):
    robot = FaultOnTheWayBack(ROBOT.neutral, 3)
    run, log, _ = make_run(tmp_path, 8, robot=robot, on_robot_fault="pause")
    told = []
    real_tell = run.optimizer.tell
    run.optimizer.tell = lambda p, y: (told.append(list(p)), real_tell(p, y))
    run.run()
    trials = read_trials(log.run_dir)[0]
    assert robot.cleared == 1 and [t["status"] for t in trials] == ["ok"] * 8
    assert trials[3]["params"] in told                 # the trial before the fault was paid for and told


def test_a_fault_on_the_way_back_to_neutral_ends_an_aborting_run_with_the_trial_before_kept(tmp_path):
    run, log, _ = make_run(tmp_path, 8, robot=FaultOnTheWayBack(ROBOT.neutral, 3))
    with pytest.raises(RobotFault, match="does not follow"):
        run.run()
    assert [t["status"] for t in read_trials(log.run_dir)[0]] == ["ok"] * 4


def test_a_pose_not_reached_is_a_robot_failure_never_told_and_the_run_goes_on(tmp_path):
    class Stuck(InstantRobot):
        def move(self, values):
            arrival = super().move(values)
            if len(self.moves) == 2:
                raise TrialInvalid("the face did not reach the pose: x14 200->120")
            return arrival

    run, log, _ = make_run(tmp_path, 5, robot=Stuck(ROBOT.neutral))
    told = []
    real_tell = run.optimizer.tell
    run.optimizer.tell = lambda p, y: (told.append(list(p)), real_tell(p, y))
    run.run()
    trials = read_trials(log.run_dir)[0]
    assert trials[1]["status"] == "failed" and trials[1]["failure_cause"] == "robot"
    assert "x14 200->120" in trials[1]["failure"] and trials[1]["measured"] is None
    assert trials[1]["params"] not in told and len(trials) == 5
    assert all(t["measured"] == t["values"] for t in trials if t["status"] == "ok")


class FrozenCamera:
    """An analytic face whose camera sees the face as at neutral (locked crop unchanged) after
    every move: readings that say the face moved, a face that did not."""

    def __init__(self, frozen_from):
        self.face = AnalyticFace(ROBOT, SPACE, PEAK)
        self.frozen_from = frozen_from

    def __call__(self, robot):
        score = self.face(robot)

        def scored(not_before):
            s = score(not_before)
            s.change_from_neutral = 0.0 if self.face.calls >= self.frozen_from else 0.05
            return s
        return scored


def test_a_large_move_the_camera_did_not_see_fails_the_trial(tmp_path):
    run, log, _ = make_run(tmp_path, 8, face=FrozenCamera(frozen_from=4), on_robot_fault="abort")
    with pytest.raises(RunAborted, match="the camera saw no change"):
        run.run()
    trials = read_trials(log.run_dir)[0]
    seen, unseen = trials[:3], [t for t in trials[3:] if t["status"] != "ok"]
    assert all(t["status"] == "ok" for t in seen)
    assert unseen and all(t["failure_cause"] == "robot" and "the camera saw no change" in t["failure"]
                          and t["objective"] is None for t in unseen)


def test_the_camera_check_spares_small_moves_and_runs_without_a_lock():
    from borfeo_ros.run.camera_check import camera_saw_move
    far = list(ROBOT.neutral)
    far[31] = 110 + 0
    far[9] = 255
    assert not camera_saw_move(far, ROBOT.neutral, 0.0)
    assert camera_saw_move(far, ROBOT.neutral, 0.01)
    assert camera_saw_move(far, ROBOT.neutral, None)        # no lock: nothing to judge by
    near = list(ROBOT.neutral)
    near[31] = 40
    assert camera_saw_move(near, ROBOT.neutral, 0.0)
