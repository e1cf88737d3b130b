"""optimizer_node: BORFEO's main loop over ROS (nodes/optimizer_node runs main()).

With ~emotion (or ~resume) it runs once and exits when the run ends, so
`roslaunch borfeo optimize.launch emotion:=sadness` is the whole job;
without, it serves /borfeo/optimize goals, one run at a time.

The run itself is borfeo_ros.run.runner's (settings, resume, earlier runs,
the human model, the library, the outcome and exit status). This node is
its ROS wiring: the parameters, a pre-flight check through the clients that
finds a silent controller, camera or scorer in seconds before the run takes
the face, the action server, borfeo/trials and borfeo/run_state, the report
(rosrun borfeo report) and the end of the launch.
"""

import os
import queue
import signal
import subprocess
import threading
import time

import actionlib
import rospy

from borfeo.msg import EmotionScores, OptimizeAction, OptimizeFeedback, OptimizeResult, Trial
from borfeo_ros.emotions import EMOTIONS
from borfeo_ros.run.config import RunConfig, RunConfigError, nonempty
from borfeo_ros.run.ports import ScorerUnavailable
from borfeo_ros.run.runner import EXIT, SETUP_ERRORS, Runner, ScorerIdentity, face_box_to_keep, outcome_of
from borfeo_wiring.clients import BridgeClient, ScorerClient
from borfeo_wiring.launch_check import roslaunch_argv
from borfeo_wiring.params import load_library, load_robot_param, runs_root
from borfeo_wiring.run_state import RunStatus
from borfeo_wiring.web_comparisons import ComparisonService
from borfeo_wiring.web_ratings import RatingService


def scores_msg(record):
    return EmotionScores(labels=list(EMOTIONS), scores=[record["scores"][e] for e in EMOTIONS],
                         face_found=bool(record.get("face_found")), n_frames=0, backend=record.get("backend", ""))


def trial_msg(record, state, n_trials, run_dir):
    """borfeo/trials' message of a trial record of the run in `run_dir`."""
    timings = record.get("timings") or {}
    msg = Trial(index=record["index"], n_trials=n_trials, emotion=record["emotion"], phase=record["phase"],
                run_dir=os.path.abspath(run_dir) if run_dir else "", image=record.get("image") or "",
                status=record["status"], failure_cause=record.get("failure_cause") or "",
                failure=record.get("failure") or "",
                params=[float(p) for p in record["params"]], values=bytes(record["values"]),
                measured=bytes(record.get("measured") or []), scores=scores_msg(record),
                capture_seconds=timings.get("capture", 0.0), inference_seconds=timings.get("inference", 0.0),
                trial_seconds=timings.get("trial", 0.0),
                objective=record["objective"] if record["objective"] is not None else float("nan"),
                best_objective=state.best_objective if state.best_index >= 0 else float("nan"),
                best_index=max(state.best_index, 0))
    msg.header.stamp = rospy.Time.now()
    return msg


def optimize_result(run):
    """The action's result for a runner's RunResult."""
    result = OptimizeResult(success=run.success, run_dir=run.run_dir, trials_done=run.trials_done,
                            message=run.message)
    if run.best is not None:
        result.best_values = bytes(run.best["values"])
        result.best_objective = run.best["objective"]
        result.best_scores = scores_msg(run.best_trial)
    elif run.reached and run.best_trial is not None:
        # A babble run has no best: its trial of the highest of the six scores (its logged objective).
        result.best_values = bytes(run.best_trial["values"])
        result.best_objective = run.best_trial["objective"]
        result.best_scores = scores_msg(run.best_trial)
    return result


class RosLogger:
    """The loop's logger, printing through rospy (one line per trial)."""

    def info(self, fmt, *args):
        rospy.loginfo(fmt, *args)

    def warning(self, fmt, *args):
        rospy.logwarn(fmt, *args)

    def error(self, fmt, *args):
        rospy.logerr(fmt, *args)


def scorer_identity():
    """The scorer's backend and version, as scorer_node publishes them (None until it has)."""
    return ScorerIdentity(rospy.get_param("/borfeo/scorer/backend", None),
                          rospy.get_param("/borfeo/scorer/version", None))


class OptimizerNode:
    def __init__(self):
        self.robot = load_robot_param()
        base = RunConfig.from_params(lambda name, default: rospy.get_param("~" + name, default))
        base.emotion = nonempty(base.emotion)
        base.human_model = nonempty(base.human_model)
        self.runs_root = runs_root()
        self.runner = Runner(base, self.robot, self.runs_root, lambda root: load_library(self.robot, root),
                             allow_resume_outside=bool(rospy.get_param("~allow_resume_outside_runs_root", False)),
                             logger=RosLogger())
        self.write_report = bool(rospy.get_param("~report", True))
        self.bridge = BridgeClient(base.move_timeout, base.lease_ttl)
        self.scorer = ScorerClient(base.n_frames, base.score_timeout)
        self.trials_pub = rospy.Publisher("borfeo/trials", Trial, queue_size=100)
        self.ratings = RatingService()
        self.comparisons = ComparisonService()      # objective preference / preference_blend
        self.status = RunStatus()     # borfeo/run_state and borfeo/cancel_run
        self.server = None

    def prepare(self, emotion="", n_trials=0, n_initial=0, seed=None, resume_dir="", extend_to=0, mode="",
                objective="", mix="", profile=""):
        """The runner's checks of a run (RunConfigError: refused); nothing moves, nothing is written.
        `mode` '' is the node's ~mode (a goal's empty mode: an emotion run); `objective` '' the node's."""
        return self.runner.prepare(emotion, n_trials, n_initial, seed, resume_dir, extend_to, scorer_identity(),
                                   mode=mode, score_photo=self.scorer.score_photo, objective=objective, mix=mix,
                                   profile=profile)

    # ---- before the first trial ------------------------------------------------
    def check_setup(self, cfg):
        """Controller, camera and scorer answer, each a clear message within seconds; nothing moves."""
        timeout = cfg.preflight_timeout
        self.bridge.wait_connected(timeout=max(timeout, 15.0))
        self.scorer.wait_ready(timeout=max(timeout, 15.0))
        self.scorer.wait_frames(cfg.n_frames, timeout)

    def preflight(self, cfg, keep_box=None):
        """With the face: the scorer finds it at neutral (and locks its box when the head is fixed,
        `keep_box` when the neutral frames agree with it). Returns the locked box, or None."""
        arrival = self.bridge.move(list(self.robot.neutral))
        try:
            score = self.scorer(arrival.stamp + cfg.settle)
        except ScorerUnavailable as e:
            raise ScorerUnavailable("pre-flight: the scorer did not answer at neutral: %s" % e) from None
        if not score.face_found:
            raise ScorerUnavailable("pre-flight: the scorer finds no face at neutral (%s): check that the camera "
                                    "frames the whole face" % (score.message or "no face"))
        if not (cfg.face_lock == "on" or (cfg.face_lock == "auto" and self.robot.head_fixed)):
            return None
        face_box, _ = self.scorer.lock_face(arrival.stamp + cfg.settle, keep_box)
        why = ""
        if keep_box and list(face_box) == list(keep_box):
            why = "; the earlier trials' box, which today's neutral agrees with"
        elif keep_box:
            why = "; the earlier trials' %s disagrees with today's neutral: their scores are of another crop" % (
                list(keep_box),)
        rospy.loginfo("pre-flight: face box locked at %s for the run (the head does not move)%s", face_box, why)
        return face_box

    # ---- a run ------------------------------------------------------------------
    def execute(self, plan, should_stop, feedback=lambda msg: None, source="goal"):
        """Take the face, check the set-up, run, finish: the runner's RunResult."""
        cfg = plan.cfg
        # borfeo/run_state names a babble run's kind where an emotion run names its emotion (a babble
        # run's trials on borfeo/trials have none).
        cancel = self.status.begin("babble" if cfg.babble else cfg.emotion, cfg.n_trials, source)
        for w in plan.warnings:
            rospy.logwarn("optimizer: %s", w)

        def on_trial(record, state):
            # The run directory is the one the runner announced (RunStatus.running) before its first trial.
            msg = trial_msg(record, state, cfg.n_trials, self.status.run_dir)
            self.trials_pub.publish(msg)
            feedback(msg)

        try:
            self.check_setup(cfg)
            self.bridge.take_face("%s (%s run)" % (rospy.get_name(), "babble" if cfg.babble else cfg.emotion))
            try:
                face_box = self.preflight(cfg, face_box_to_keep(plan))
                self.scorer.n_frames = cfg.n_frames          # a resumed run's own
                return self.runner.run(plan, self.bridge, self.scorer, lambda: should_stop() or cancel.is_set(),
                                       on_trial, events=self.status, face_box=face_box,
                                       ratings=self.ratings.collector, comparisons=self.comparisons.collector,
                                       scorer=scorer_identity(),
                                       report=self._report)
            finally:
                self.scorer.release_face_lock()
                self.bridge.release_face()
        except Exception as e:
            self.status.ended("failed", str(e))
            raise

    def _report(self, run_dir):
        """The run's HTML report, into the run directory (its path, or '' when off or failed)."""
        if not self.write_report:
            return ""
        out = os.path.join(run_dir, "report")
        try:
            proc = subprocess.run(["rosrun", "borfeo", "report", run_dir, "-o", out], stdout=subprocess.PIPE,
                                  stderr=subprocess.STDOUT, timeout=300)
        except (OSError, subprocess.TimeoutExpired) as e:
            rospy.logwarn("report: not written: %s", e)
            return ""
        if proc.returncode != 0:
            rospy.logwarn("report: not written: %s", proc.stdout.decode(errors="replace").strip()[-400:])
            return ""
        path = os.path.join(out, "index.html")
        rospy.loginfo("report: %s", path)
        return path

    # ---- goals --------------------------------------------------------------------
    def serve(self):
        """Take goals on /borfeo/optimize, one run at a time. A goal is checked before
        it touches anything; while a run is going another is refused unless it asks
        to preempt. Only without ~emotion: a one-run node offers no server, so it
        cannot take another node's goals (actionlib's topics do not remap with the
        action's name)."""
        self.goals = queue.Queue()
        self.current = None                 # (goal handle, stop event) of the run in progress
        self.goal_lock = threading.Lock()
        self.server = actionlib.ActionServer("borfeo/optimize", OptimizeAction, self.on_goal, self.on_cancel,
                                             auto_start=False)
        self.server.start()
        # Its status timer stops before rospy closes the topics, else a shutdown can print a
        # traceback of a publish to the closed status topic (the node did not crash).
        rospy.on_shutdown(self.server.status_timer.shutdown)
        threading.Thread(target=self._work, name="runs", daemon=True).start()
        rospy.loginfo("optimizer_node: ready on %s (runs under %s)", rospy.resolve_name("borfeo/optimize"),
                      self.runs_root)

    def on_goal(self, gh):
        goal = gh.get_goal()
        try:
            if not goal.resume_dir and goal.n_trials < 1:
                raise RunConfigError("a goal needs n_trials >= 1 (0 is only for a resume: as planned)")
            # A goal's mode: babble, else an emotion run (a goal of before the field has none).
            plan = self.prepare(goal.emotion, goal.n_trials, goal.n_initial, goal.seed if goal.seed >= 0 else None,
                                goal.resume_dir, goal.extend_to, mode=getattr(goal, "mode", "") or "optimize",
                                objective=goal.objective, mix=goal.mix, profile=goal.profile)
        except RunConfigError as e:
            gh.set_rejected(OptimizeResult(success=False, message=str(e)), str(e))
            return
        with self.goal_lock:
            busy = self.current is not None or not self.goals.empty()
            if busy and not goal.preempt:
                text = "a run is going on; cancel it, or send the goal with preempt: true"
                gh.set_rejected(OptimizeResult(success=False, message=text), text)
                return
            if busy:
                self._cancel_all()
            gh.set_accepted()
            self.goals.put((gh, plan))

    def _cancel_all(self):
        if self.current is not None:
            self.current[1].set()
        while not self.goals.empty():
            gh, _ = self.goals.get_nowait()
            gh.set_canceled(OptimizeResult(success=False, message="preempted before it started"))

    def on_cancel(self, gh):
        with self.goal_lock:
            if self.current is not None and self.current[0] == gh:
                self.current[1].set()
                self.status.cancelling("by an actionlib cancel")
                return
            waiting = []
            while not self.goals.empty():
                waiting.append(self.goals.get_nowait())
            for item in waiting:
                if item[0] == gh:
                    gh.set_canceled(OptimizeResult(success=False, message="cancelled before it started"))
                else:
                    self.goals.put(item)

    def _work(self):
        while not rospy.is_shutdown():
            try:
                gh, plan = self.goals.get(timeout=0.5)
            except queue.Empty:
                continue
            stop = threading.Event()
            with self.goal_lock:
                self.current = (gh, stop)
            try:
                run = self.execute(plan, lambda: stop.is_set() or rospy.is_shutdown(),
                                   lambda msg: gh.publish_feedback(OptimizeFeedback(trial=msg)))
                outcome, result = run.outcome, optimize_result(run)
            except SETUP_ERRORS as e:
                # An accepted goal whose run could not start failed (a refusal is for the goal's own checks).
                outcome, result = "failed", OptimizeResult(success=False, message=str(e))
                rospy.logerr("optimizer: %s", e)
            with self.goal_lock:
                self.current = None
            if outcome == "cancelled":
                gh.set_canceled(result, result.message)
            elif outcome == "done":
                gh.set_succeeded(result, result.message)
            else:
                gh.set_aborted(result, result.message)


def end_launch(wait=2.0):
    """Stop the roslaunch that started this node (a run that ended, or was refused, is
    not a crash: roslaunch would announce a required node's exit as 'REQUIRED process
    has died'), and give it up to `wait` s to stop this node too, so that it sees the
    launch ending before it sees this node gone."""
    parent = os.getppid()
    if roslaunch_argv(parent) is None:
        return
    os.kill(parent, signal.SIGINT)
    deadline = time.monotonic() + wait
    while not rospy.is_shutdown() and time.monotonic() < deadline:
        time.sleep(0.05)


def refuse(problem):
    """The one line that says why the run does not start; the launch ends with it."""
    rospy.logfatal("optimizer: refused: %s", problem)
    end_launch()
    raise SystemExit(EXIT["refused"])


def main():
    rospy.init_node("optimizer_node")
    try:
        node = OptimizerNode()
    except RunConfigError as e:
        refuse(e)
    emotion, resume = node.runner.base.emotion, nonempty(rospy.get_param("~resume", ""))
    base = node.runner.base
    if not (emotion or resume or base.babble or base.photo):  # mode:=babble, photo:= are one-run launches too
        node.serve()
        rospy.spin()
        return
    try:
        plan = node.prepare(emotion, resume_dir=resume, extend_to=int(rospy.get_param("~extend_to", 0) or 0))
        outcome = node.execute(plan, rospy.is_shutdown, source="launch").outcome
    except SETUP_ERRORS as e:
        outcome = outcome_of(e)
        rospy.logfatal("optimizer: %s%s", "refused: " if outcome == "refused" else "", e)
    if rospy.get_param("~stay_after_run", False) and outcome != "refused" and not rospy.is_shutdown():
        # web:=true: the console shows how the run ended until the launch is stopped
        # (a refusal still ends the launch at once, in its one line).
        rospy.loginfo("run %s; the launch stays up for the console: Ctrl-C ends it", outcome)
        rospy.spin()
    else:
        # The launch ends with the run: stop it cleanly (a cancel or Ctrl-C is no error).
        end_launch()
    rospy.signal_shutdown("run %s" % outcome)
    raise SystemExit(EXIT[outcome])
