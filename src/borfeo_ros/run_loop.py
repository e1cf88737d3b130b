"""One optimization run on a robot: ask, move, score, log, tell.

The robot and the scorer are injected (ROS services and topics in the node;
the simulated face and a scorer called directly in tests and benchmarks),
and so is logging, so the loop runs without ROS.

Order within a trial, chosen so that nothing paid for is lost and the robot
does not wait for the model when it need not:
  ask -> move to the pose, settle -> score -> write the trial (fsync)
  -> start the move back to neutral -> tell (GP fit runs during the move)
  -> wait for neutral.
A trial whose frames show no face is written after one more look, at
neutral: found there, the pose hid the face (failure_cause "pose", told to
the optimizer as a bad point); not found, the camera or the scene is at
fault (failure_cause "setup", not told). Only the face moved in between.
"""

import itertools
import logging
import time
from dataclasses import dataclass, field
from typing import Callable, List, Optional

import numpy as np

from .emotions import EMOTIONS
from .objective import objective_value
from .trial_log import utc_now


class RobotUnavailable(RuntimeError):
    """The robot refused a command or stopped answering."""


class ScorerUnavailable(RuntimeError):
    """The scorer could not be reached or timed out."""


class RunCancelled(Exception):
    """The run was asked to stop."""


class RunAborted(RuntimeError):
    """Too many trials failed in a row: something outside the loop is broken."""


@dataclass
class Score:
    scores: np.ndarray              # 7 probabilities, project order
    face_found: bool
    image: Optional[np.ndarray] = None   # the scored frame (BGR), saved with the trial
    backend: str = ""
    message: str = ""
    # Where the scoring time went, if the scorer says: waiting for frames, scoring them.
    capture_s: Optional[float] = None
    inference_s: Optional[float] = None
    # Stamp of the last scored frame (the clock of not_before), if the scorer
    # films: a retry then asks for frames after it, not the same frames again.
    frame_stamp: Optional[float] = None


@dataclass
class RunSettings:
    emotion: str
    n_trials: int = 100
    objective: str = "target"
    return_to_neutral: bool = True
    settle: float = 0.5
    score_retries: int = 2
    robot_retries: int = 2
    robot_retry_wait: float = 2.0
    save_images: bool = True
    # Failed trials in a row (scorer gone, camera off the face) that end the
    # run instead of spending the whole budget on failures.
    max_consecutive_failures: int = 3
    # Poses in a row that hid a face seen at neutral: the optimizer learns from
    # each, so more are allowed; so many mean the camera frames the face badly.
    max_consecutive_hidden_faces: int = 10


@dataclass
class RunState:
    trials: List[dict] = field(default_factory=list)
    best_index: int = -1
    best_objective: float = float("-inf")

    @property
    def best(self):
        return self.trials_by_index().get(self.best_index)

    def trials_by_index(self):
        return {t["index"]: t for t in self.trials}

    def add(self, trial):
        self.trials.append(trial)
        if trial.get("status") == "ok" and trial["objective"] > self.best_objective:
            self.best_objective = trial["objective"]
            self.best_index = trial["index"]


class OptimizationRun:
    """Drives trials; `robot` has move(values) -> arrival time, start_move(values),
    wait_idle() -> arrival time; `score(not_before)` returns a Score or raises ScorerUnavailable."""

    def __init__(self, settings, space, optimizer, robot, score, log, neutral,
                 seeds=(), logger=None, should_stop: Callable[[], bool] = lambda: False,
                 on_trial: Callable[[dict, RunState], None] = lambda t, s: None):
        self.settings = settings
        self.space = space
        self.optimizer = optimizer
        self.robot = robot
        self.score = score
        self.log = log
        self.neutral = list(neutral)
        self.seeds = list(seeds)          # [(label, values)] evaluated first
        self.logger = logger or logging.getLogger("borfeo.run")
        self.should_stop = should_stop
        self.on_trial = on_trial
        self.state = RunState()
        self._last_tell = 0.0

    # ---- resume -----------------------------------------------------------
    def restore(self, trials):
        """Tell earlier trials to the optimizer in one fit."""
        xs, ys = [], []
        for t in trials:
            self.state.add(t)
            if t.get("status") == "ok":
                xs.append(t["params"])
                ys.append(t["objective"])
            elif t.get("failure_cause") == "pose":
                self.optimizer.mark_face_hidden(t["params"])
            else:
                self.optimizer.mark_failed(t["params"])
        self.optimizer.tell_many(xs, ys)
        done = {t.get("seed") for t in trials if t.get("phase") == "seed"}
        self.seeds = [(label, v) for label, v in self.seeds if label not in done]

    # ---- one trial --------------------------------------------------------
    def _robot(self, action, *args):
        """Run a robot action; on failure pause and retry a bounded number of times."""
        for attempt in range(self.settings.robot_retries + 1):
            try:
                return action(*args)
            except RobotUnavailable as e:
                if attempt == self.settings.robot_retries or self.should_stop():
                    raise
                self.logger.warning("robot unavailable (%s); pausing %.1f s", e, self.settings.robot_retry_wait)
                time.sleep(self.settings.robot_retry_wait)

    def _measure(self, values):
        """Move, settle, score: (Score, timings); raises after bounded retries."""
        timings = {}
        t0 = time.monotonic()
        arrived = self._robot(self.robot.move, values)
        timings["move"] = time.monotonic() - t0
        if self.should_stop():
            raise RunCancelled()
        t0 = time.monotonic()
        not_before = self._settle(arrived)
        timings["settle"] = time.monotonic() - t0
        last_error = None
        score = None
        t0 = time.monotonic()
        for attempt in range(self.settings.score_retries + 1):
            try:
                score = self.score(not_before)
            except ScorerUnavailable as e:
                last_error = "scorer unavailable: %s" % e
                self.logger.warning("trial scoring failed (%s), attempt %d", e, attempt + 1)
                continue
            for part in ("capture", "inference"):
                seconds = getattr(score, part + "_s")
                if seconds is not None:
                    timings[part] = timings.get(part, 0.0) + seconds
            if score.face_found:
                break
            if score.frame_stamp is not None:
                not_before = max(not_before, score.frame_stamp + 1e-6)
            last_error = "no face found" + (": " + score.message if score.message else "")
            self.logger.warning("no face in the frame, attempt %d", attempt + 1)
        timings["score"] = time.monotonic() - t0
        return score, last_error, timings

    def _settle(self, arrived):
        """Let the face settle after arriving; frames from the returned time on show it still."""
        if self.settings.settle > 0:
            time.sleep(self.settings.settle)
        return arrived + self.settings.settle

    def _face_found_at_neutral(self):
        """Wait for neutral and look again (after a pose showed no face)."""
        not_before = self._settle(self._robot(self.robot.wait_idle))
        try:
            return self.score(not_before).face_found
        except ScorerUnavailable:
            return False

    def _trial(self, index, params, phase, seed_label, ask_time):
        values = self.space.to_values(params)
        t_start = time.monotonic()
        score, error, timings = self._measure(values)
        timings["ask"] = ask_time
        timings["tell_previous"] = self._last_tell
        ok = score is not None and score.face_found
        face_lost = score is not None and not score.face_found
        scores = score.scores if score is not None else np.zeros(len(EMOTIONS))
        objective = objective_value(scores, self.settings.emotion, self.settings.objective) if ok else None
        record = {
            "index": index, "phase": phase, "emotion": self.settings.emotion,
            "params": [int(p) for p in params], "values": [int(v) for v in values],
            "scores": {e: float(s) for e, s in zip(EMOTIONS, scores)},
            "objective": objective, "face_found": ok,
            "status": "ok" if ok else "failed", "failure": None if ok else error,
            "failure_cause": None if ok else "setup",
            "image": None, "backend": score.backend if score is not None else "",
            "stamp": utc_now(), "timings": timings,
        }
        if seed_label:
            record["seed"] = seed_label
        t0 = time.monotonic()
        if self.settings.save_images and score is not None and score.image is not None:
            record["image"] = self.log.save_image(index, score.image)
        record["timings"]["log"] = time.monotonic() - t0
        record["timings"]["trial"] = time.monotonic() - t_start
        try:
            if face_lost:
                self.robot.start_move(self.neutral)
                if self._face_found_at_neutral():
                    record["failure_cause"] = "pose"
                    record["failure"] += " (found at neutral: the pose hides it)"
        finally:
            self.log.append(record)       # durable before the next pose, even if the robot went away
            self.state.add(record)
        if self.settings.return_to_neutral and not face_lost:
            self.robot.start_move(self.neutral)
        t0 = time.monotonic()
        if ok:
            self.optimizer.tell(params, objective)
        elif record["failure_cause"] == "pose":
            self.optimizer.mark_face_hidden(params)
        else:
            self.optimizer.mark_failed(params)
        self._last_tell = time.monotonic() - t0
        if self.settings.return_to_neutral:
            self._robot(self.robot.wait_idle)
        return record

    def _check_failure_streak(self):
        streak = list(itertools.takewhile(lambda t: t["status"] != "ok", reversed(self.state.trials)))
        setup = [t for t in streak if t.get("failure_cause") != "pose"]
        if len(setup) >= self.settings.max_consecutive_failures:
            raise RunAborted("%d trials in a row failed (last: %s)" % (len(setup), setup[0]["failure"]))
        if len(streak) >= self.settings.max_consecutive_hidden_faces:
            raise RunAborted("the face was lost at %d poses in a row although found at neutral: "
                             "check that the camera frames the whole face" % len(streak))

    def _log_progress(self, t):
        if t["status"] == "ok":
            self.logger.info("trial %3d %-7s %s=%.3f  best=%.3f (trial %d)", t["index"], t["phase"],
                             self.settings.emotion, t["objective"], self.state.best_objective,
                             self.state.best_index)
        else:
            self.logger.warning("trial %3d %-7s FAILED: %s", t["index"], t["phase"], t["failure"])

    def run(self):
        """Run the remaining budget; returns the RunState. Ends the face at neutral."""
        try:
            while len(self.state.trials) < self.settings.n_trials:
                if self.should_stop():
                    raise RunCancelled()
                index = len(self.state.trials)
                t0 = time.monotonic()
                if self.seeds:
                    label, values = self.seeds.pop(0)
                    params, phase, seed_label = self.space.from_values(values), "seed", label
                else:
                    params, phase = self.optimizer.ask()
                    seed_label = None
                ask_time = time.monotonic() - t0
                t = self._trial(index, params, phase, seed_label, ask_time)
                self._log_progress(t)
                self.on_trial(t, self.state)
                self._check_failure_streak()
        except RunCancelled:
            self.logger.info("run cancelled after %d trials", len(self.state.trials))
            raise
        finally:
            try:
                self.robot.start_move(self.neutral)
                self.robot.wait_idle()
            except RobotUnavailable as e:
                self.logger.error("could not return the face to neutral: %s", e)
        return self.state
