"""optimizer_node: BORFEO's main loop over ROS (nodes/optimizer_node runs main()).

With ~emotion (or ~resume) it runs once and exits when the run ends, so
`roslaunch borfeo optimize.launch emotion:=sadness` is the whole job;
without, it serves /borfeo/optimize goals, one run at a time.

A run keeps its word: everything that can be refused is checked before
anything moves (settings, the runs root, the resume directory, the model
file); a pre-flight check finds a silent controller, camera or scorer in
seconds, before the run takes the face;
the expression library changes only when a finished run earns it; the run
directory ends with outcome.yaml, summary.md and the report.
"""

import os
import platform
import queue
import signal
import subprocess
import threading
import time
from dataclasses import dataclass
from typing import Any, List

import actionlib
import rospy
import yaml

from borfeo.msg import EmotionScores, OptimizeAction, OptimizeFeedback, OptimizeResult, Trial
from borfeo_ros import __version__
from borfeo_ros.emotions import EMOTIONS
from borfeo_ros.robot.expressions import ExpressionError
from borfeo_ros.files import folder_problem, write_shared_file
from borfeo_ros.run.objective import MODEL_OBJECTIVES
from borfeo_ros.run.optimizer import ExpressionOptimizer
from borfeo_ros.run.prior_runs import PriorTrials, find_prior_runs, load_prior_trials, split_dirs
from borfeo_ros.run.ratings_collector import MODES as RATED_OBJECTIVES, RatedScorer
from borfeo_ros.run.config import RunConfig, RunConfigError, nonempty
from borfeo_ros.run.loop import (OptimizationRun, RobotUnavailable, RunAborted, RunCancelled, RunSettings,
                                 ScorerUnavailable, TrialInvalid)
from borfeo_ros.run.results import best_record, library_decision, save_to_library, summary_text
from borfeo_ros.robot.space import ParameterSpace
from borfeo_ros.run.trial_log import RUN, RunLog, read_run_config
from borfeo_wiring.clients import BridgeClient, ScorerClient
from borfeo_wiring.launch_check import roslaunch_argv
from borfeo_wiring.params import load_library, load_robot_param, runs_root
from borfeo_wiring.run_state import RunStatus
from borfeo_wiring.web_ratings import RatingService

# Exit status of a one-run node (also in outcome.yaml): scripts can tell how the run ended.
EXIT = {"done": 0, "failed": 1, "refused": 2, "cancelled": 3}


def package_versions():
    import numpy
    import sklearn
    import skopt
    return {"borfeo": __version__, "python": platform.python_version(), "numpy": numpy.__version__,
            "scikit-optimize": skopt.__version__, "scikit-learn": sklearn.__version__}


def scores_msg(record):
    return EmotionScores(labels=list(EMOTIONS), scores=[record["scores"][e] for e in EMOTIONS],
                         face_found=bool(record.get("face_found")), n_frames=0, backend=record.get("backend", ""))


def trial_msg(record, state, n_trials):
    timings = record.get("timings") or {}
    msg = Trial(index=record["index"], n_trials=n_trials, emotion=record["emotion"], phase=record["phase"],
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


class RosLogger:
    """The loop's logger, printing through rospy (one line per trial)."""

    def info(self, fmt, *args):
        rospy.loginfo(fmt, *args)

    def warning(self, fmt, *args):
        rospy.logwarn(fmt, *args)

    def error(self, fmt, *args):
        rospy.logerr(fmt, *args)


@dataclass
class Plan:
    """A run that passed every check that needs no robot."""
    cfg: RunConfig
    warnings: List[str]
    model: Any = None          # objective human_model: the loaded model
    run_dir: str = ""          # resume: the run to continue
    stored: Any = None         # resume: its run.yaml
    prior: Any = None          # ~prior_runs: the earlier runs' trials (PriorTrials)


class OptimizerNode:
    def __init__(self):
        self.robot = load_robot_param()
        self.base = RunConfig.from_params(lambda name, default: rospy.get_param("~" + name, default))
        self.base.emotion = nonempty(self.base.emotion)
        self.base.human_model = nonempty(self.base.human_model)
        self.base.validate()
        self.runs_root = runs_root()
        problem = folder_problem(self.runs_root)
        if problem:
            raise RunConfigError("runs_root %s: %s; runs_root:= a folder this user can write" % (
                self.runs_root, problem))
        self.allow_outside = bool(rospy.get_param("~allow_resume_outside_runs_root", False))
        self.write_report = bool(rospy.get_param("~report", True))
        self.bridge = BridgeClient(self.base.move_timeout, self.base.lease_ttl)
        self.scorer = ScorerClient(self.base.n_frames, self.base.score_timeout)
        self.trials_pub = rospy.Publisher("borfeo/trials", Trial, queue_size=100)
        self.ratings = RatingService()
        self.status = RunStatus()     # borfeo/run_state and borfeo/cancel_run
        self.server = None
        self.face_box = None       # the box the scorer holds for the run in progress, if locked

    # ---- before anything moves -------------------------------------------------
    def prepare(self, emotion="", n_trials=0, n_initial=0, seed=None, resume_dir="", extend_to=0):
        """Check the settings, the resume directory and the model file; nothing moves, nothing is written."""
        asked = self.base.with_changes(emotion=emotion or None, n_trials=n_trials or None,
                                       n_initial=n_initial or None, seed=seed)
        if resume_dir:
            run_dir = self._resume_dir(resume_dir)
            stored = read_run_config(run_dir)
            cfg = self.base.resumed(RunConfig.from_stored(stored), asked, extend_to)
        else:
            if not asked.emotion:
                raise RunConfigError("no emotion given (emotion:=sadness, or a goal's emotion)")
            if extend_to:
                raise RunConfigError("extend_to lengthens a resumed run; a new run takes n_trials")
            run_dir, stored, cfg = "", None, asked
        warnings = cfg.validate()
        return Plan(cfg, warnings, self._human_model(cfg), run_dir, stored,
                    self._prior_trials(cfg, run_dir, stored))

    def _prior_trials(self, cfg, run_dir, stored=None):
        """~prior_runs: the earlier runs' trials, refused when a named run does not match this one.
        A resumed run takes the runs it was started with (auto would find newer ones)."""
        if not cfg.prior_runs:
            return PriorTrials()
        settings = {"space": cfg.space, "antagonists": cfg.antagonists, "objective": cfg.objective}
        told = ((stored or {}).get("prior_trials") or {}).get("runs")
        if run_dir and told is not None:
            dirs, strict = [r["dir"] for r in told if r.get("used")], False
        elif cfg.prior_runs == "auto":
            dirs, strict = find_prior_runs(self.runs_root, cfg.emotion, self.robot.sha256, settings,
                                           exclude=[run_dir]), False
        else:
            dirs, strict = split_dirs(cfg.prior_runs), True
        space = ParameterSpace(self.robot, cfg.space, cfg.antagonists)
        try:
            return load_prior_trials(dirs, cfg.emotion, self.robot.sha256, space, settings, strict=strict)
        except ValueError as e:
            raise RunConfigError("~prior_runs: %s" % e) from None

    def _resume_dir(self, path):
        run_dir = os.path.realpath(os.path.expanduser(path))
        root = os.path.realpath(self.runs_root)
        if not self.allow_outside and os.path.commonpath([run_dir, root]) != root:
            raise RunConfigError("resume %s is not under the runs root %s (~allow_resume_outside_runs_root:=true "
                                 "allows it)" % (run_dir, root))
        return run_dir

    def _human_model(self, cfg):
        """objective human_model: the model of people's ratings, refused if made for another scorer."""
        if cfg.objective not in MODEL_OBJECTIVES:
            return None
        from borfeo_ros.analysis.human_model import HumanModelError, load_human_model
        if not cfg.human_model:
            raise RunConfigError("objective human_model needs ~human_model:=FILE (from rosrun borfeo fit_human_model)")
        try:
            return load_human_model(os.path.expanduser(cfg.human_model),
                                    backend=rospy.get_param("/borfeo/scorer/backend", None),
                                    version=rospy.get_param("/borfeo/scorer/version", None))
        except HumanModelError as e:
            raise RunConfigError("~human_model: %s" % e) from None

    def check_setup(self, cfg):
        """Controller, camera and scorer answer, each a clear message within seconds; nothing moves."""
        timeout = cfg.preflight_timeout
        self.bridge.wait_connected(timeout=max(timeout, 15.0))
        self.scorer.wait_ready(timeout=max(timeout, 15.0))
        self.scorer.wait_frames(cfg.n_frames, timeout)

    def preflight(self, cfg):
        """With the face: the scorer finds it at neutral (and locks its box when the head is fixed)."""
        neutral = list(self.robot.neutral)
        arrival = self.bridge.move(neutral)
        try:
            score = self.scorer(arrival.stamp + cfg.settle)
        except ScorerUnavailable as e:
            raise ScorerUnavailable("pre-flight: the scorer did not answer at neutral: %s" % e) from None
        if not score.face_found:
            raise ScorerUnavailable("pre-flight: the scorer finds no face at neutral (%s): check that the camera "
                                    "frames the whole face" % (score.message or "no face"))
        self.face_box = None
        if self._locks_face(cfg):
            self.face_box, _ = self.scorer.lock_face(arrival.stamp + cfg.settle)
            rospy.loginfo("pre-flight: face box locked at %s for the run (the head does not move)", self.face_box)

    def _locks_face(self, cfg):
        return cfg.face_lock == "on" or (cfg.face_lock == "auto" and self.robot.head_fixed)

    # ---- a run ------------------------------------------------------------------
    def execute(self, plan, should_stop, feedback=lambda msg: None, source="goal"):
        """Take the face, check the set-up, run, finish: (outcome, OptimizeResult)."""
        cfg = plan.cfg
        cancel = self.status.begin(cfg.emotion, cfg.n_trials, source)
        for w in plan.warnings:
            rospy.logwarn("optimizer: %s", w)
        try:
            self.check_setup(cfg)
            self.bridge.take_face("%s (%s run)" % (rospy.get_name(), cfg.emotion))
            try:
                self.preflight(cfg)
                return self._run(plan, lambda: should_stop() or cancel.is_set(), feedback)
            finally:
                self.scorer.release_face_lock()
                self.bridge.release_face()
        except Exception as e:
            self.status.ended("failed", str(e))
            raise

    def _seeds(self, cfg, library):
        seeds = []
        if cfg.seed_with_prototype and cfg.emotion != "neutral":
            seeds.append(("prototype", library.get("prototype_" + cfg.emotion)))
        if cfg.seed_with_best and "borfeo_" + cfg.emotion in library.names():
            seeds.append(("earlier_best", library.get("borfeo_" + cfg.emotion)))
        return seeds

    def _open_log(self, plan):
        if plan.run_dir:
            log, _, trials, problem = RunLog.resume(plan.run_dir)
            if problem:
                rospy.logwarn("resume: %s", problem)
            if plan.cfg.n_trials != plan.stored.get("n_trials"):
                plan.stored["n_trials"] = plan.cfg.n_trials       # extend_to: the run's new plan
                write_shared_file(os.path.join(plan.run_dir, RUN),
                                  lambda f: yaml.safe_dump(plan.stored, f, sort_keys=False))
            return log, trials
        ctl = self.robot.controller
        stored = dict(plan.cfg.to_dict(),
                      robot={"name": self.robot.name, "file": self.robot.source, "sha256": self.robot.sha256,
                             # Whether arrival is measured (feedback) or assumed (open loop).
                             "feedback": ctl.feedback, "return_topic": ctl.return_topic,
                             "arrival_tolerance": max(self.robot.arrival_tolerance.values()),
                             "speed_limit": min(self.robot.speed_limits.values())},
                      scorer={"backend": rospy.get_param("/borfeo/scorer/backend", "unknown"),
                              "version": rospy.get_param("/borfeo/scorer/version", "unknown")},
                      versions=package_versions(), started=time.strftime("%Y-%m-%dT%H:%M:%S%z"),
                      face_box_locked=self.face_box)
        if plan.prior is not None and plan.prior.runs:
            stored["prior_trials"] = plan.prior.record()
        if plan.model is not None:
            from borfeo_ros.analysis.human_model import run_record
            stored["human_model_record"] = run_record(plan.model)
        return RunLog.open_new(self.runs_root, plan.cfg.emotion, stored), []

    def _run(self, plan, should_stop, feedback):
        cfg = plan.cfg
        self.scorer.n_frames = cfg.n_frames          # a resumed run's own
        log, earlier = self._open_log(plan)
        self.status.running(log.run_dir, len(earlier))
        # The library of the runs root that holds the run (a resumed run's own).
        library = load_library(self.robot, os.path.dirname(log.run_dir))
        space = ParameterSpace(self.robot, cfg.space, cfg.antagonists)
        seeds = self._seeds(cfg, library)
        for w in cfg.budget_warnings(len(seeds)):
            if w not in plan.warnings:       # those counted the prototype alone; an earlier best is a seed too
                rospy.logwarn("optimizer: %s", w)
        optimizer = ExpressionOptimizer(space, seed=cfg.seed, n_seeds=len(seeds), **cfg.optimizer_options())
        if plan.prior is not None and len(plan.prior):
            optimizer.warm_start(plan.prior.xs, plan.prior.ys, plan.prior.hidden)
            rospy.loginfo("warm start: %d trials of %d earlier runs told to the model first",
                          len(plan.prior), sum(1 for r in plan.prior.runs if r.get("used")))
        rated = cfg.objective in RATED_OBJECTIVES
        settings = RunSettings(emotion=cfg.emotion, n_trials=cfg.n_trials,
                               objective=cfg.human_objective if rated else cfg.objective,
                               return_to_neutral=cfg.return_to_neutral, settle=cfg.settle,
                               score_retries=cfg.score_retries, robot_retries=cfg.robot_retries,
                               robot_retry_wait=cfg.robot_retry_wait,
                               max_consecutive_failures=cfg.max_consecutive_failures,
                               max_consecutive_hidden_faces=cfg.max_consecutive_hidden_faces,
                               on_robot_fault=cfg.on_robot_fault, objective_model=plan.model,
                               confirm_top=cfg.confirm_trials)

        def on_trial(record, state):
            msg = trial_msg(record, state, cfg.n_trials)
            self.trials_pub.publish(msg)
            feedback(msg)

        score = self.scorer
        if rated:
            score = RatedScorer(self.ratings.collector, self.scorer, cfg.emotion, cfg.objective, cfg.human_weight,
                                cfg.min_raters, cfg.rating_timeout or None, cfg.rate_all_emotions,
                                objective=cfg.human_objective, trial_index=lambda: len(loop.state.trials),
                                should_stop=should_stop)
        loop = OptimizationRun(settings, space, optimizer, self.bridge, score, log, self.robot.neutral,
                               seeds=seeds, logger=RosLogger(), should_stop=should_stop, on_trial=on_trial)
        if earlier:
            loop.restore(earlier)
            rospy.loginfo("resume: %d earlier trials told to the optimizer in one fit; %d to go",
                          len(earlier), max(0, cfg.n_trials - len(earlier)))
        rospy.loginfo("optimizing %s: %d trials (%d initial) in the %s space (%d dims), run %s",
                      cfg.emotion, cfg.n_trials, cfg.n_initial, space.name, space.n_dims, log.run_dir)
        started = time.monotonic()
        outcome, message = "done", ""
        try:
            loop.run()
        except RunCancelled:
            outcome, message = "cancelled", "cancelled after %d trials" % len(loop.state.trials)
        except (RobotUnavailable, ScorerUnavailable, RunAborted) as e:
            outcome, message = "failed", "stopped after %d trials: %s" % (len(loop.state.trials), e)
            rospy.logerr("optimizer: %s", message)
        return self._finish(loop, log, library, cfg, time.monotonic() - started, outcome, message)

    def _finish(self, loop, log, library, cfg, elapsed, outcome, message):
        trials = loop.state.trials
        chosen = loop.confirmed_best() if cfg.confirm_trials else None
        record = best_record(trials, cfg.emotion, cfg.top_k, cfg.min_distance, chosen)
        scorer = "%s %s" % (rospy.get_param("/borfeo/scorer/backend", "?"),
                            rospy.get_param("/borfeo/scorer/version", "?"))
        result = OptimizeResult(success=(outcome == "done" and record is not None), run_dir=log.run_dir,
                                trials_done=len(trials))
        saved, why = [], ""
        if record is not None:
            log.write_best(record)
            save, why = library_decision(library, record, outcome, cfg.save, scorer, cfg.objective, cfg.save_as)
            if save:
                try:
                    saved = save_to_library(library, record, log.run_dir, scorer, cfg.objective, cfg.save_as)
                except (ExpressionError, OSError) as e:
                    why = "could not save: %s" % e
            result.best_values = bytes(record["values"])
            result.best_objective = record["objective"]
            result.best_scores = scores_msg(loop.state.best)
            rospy.loginfo("best %s = %.3f (trial %d); library: %s", cfg.emotion, record["objective"], record["index"],
                          "saved as %s (%s)" % (", ".join(saved), why) if saved else "unchanged, %s" % why)
        log.write_text("summary.md", summary_text(trials, record, cfg.emotion, elapsed, scorer,
                                                    self.robot.controller.feedback))
        result.message = message or "%d trials; best %.3f" % (
            len(trials), record["objective"] if record else float("nan"))
        self.status.writing_report(len(trials), record)
        report = self._report(log.run_dir)
        write_outcome(log.run_dir, outcome, result.message, len(trials), record, saved, why, report)
        self.status.ended(outcome, result.message, report, record)
        rospy.loginfo("run %s: %s (%s)", outcome, result.message, log.run_dir)
        return outcome, result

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
        threading.Thread(target=self._work, name="runs", daemon=True).start()
        rospy.loginfo("optimizer_node: ready on %s (runs under %s)", rospy.resolve_name("borfeo/optimize"),
                      self.runs_root)

    def on_goal(self, gh):
        goal = gh.get_goal()
        try:
            if not goal.resume_dir and goal.n_trials < 1:
                raise RunConfigError("a goal needs n_trials >= 1 (0 is only for a resume: as planned)")
            plan = self.prepare(goal.emotion, goal.n_trials, goal.n_initial, goal.seed if goal.seed >= 0 else None,
                                goal.resume_dir, goal.extend_to)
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
                outcome, result = self.execute(plan, lambda: stop.is_set() or rospy.is_shutdown(),
                                               lambda msg: gh.publish_feedback(OptimizeFeedback(trial=msg)))
            except (RunConfigError, RobotUnavailable, ScorerUnavailable, TrialInvalid) as e:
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


def write_outcome(run_dir, outcome, message, trials_done, record, saved, why, report):
    """outcome.yaml: how the run ended, for scripts and for the next person."""
    data = {"outcome": outcome, "exit_status": EXIT[outcome], "message": message, "trials_done": trials_done,
            "best": None if record is None else {"objective": record["objective"], "trial": record["index"]},
            "library": {"saved": saved, "why": why}, "report": report,
            "finished": time.strftime("%Y-%m-%dT%H:%M:%S%z")}
    write_shared_file(os.path.join(run_dir, "outcome.yaml"), lambda f: yaml.safe_dump(data, f, sort_keys=False))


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
    emotion, resume = node.base.emotion, nonempty(rospy.get_param("~resume", ""))
    if not (emotion or resume):
        node.serve()
        rospy.spin()
        return
    try:
        plan = node.prepare(emotion, resume_dir=resume, extend_to=int(rospy.get_param("~extend_to", 0) or 0))
        outcome, _ = node.execute(plan, rospy.is_shutdown, source="launch")
    except RunConfigError as e:
        rospy.logfatal("optimizer: refused: %s", e)
        outcome = "refused"
    except (RobotUnavailable, ScorerUnavailable, TrialInvalid) as e:
        rospy.logfatal("optimizer: %s", e)
        outcome = "failed"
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
