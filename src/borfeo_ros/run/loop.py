"""One optimization run on a robot: ask, move, score, log, tell.

The robot and the scorer are injected (ROS services and topics in the node;
the simulated face and a scorer called directly in tests and benchmarks),
and so is logging, so the loop runs without ROS.

Order within a trial, chosen so that nothing paid for is lost and the robot
does not wait for the model when it need not:
  ask -> move to the pose (arrival measured), settle -> score -> verify that
  the face held the pose -> write the trial (fsync) -> start the move back to
  neutral -> tell (GP fit runs during the move) -> wait for neutral.
A trial counts only if the robot did what it was told: the measured pose
reached the target and stayed there, nobody else moved the face, the
feedback never lapsed, no fault. Otherwise it is a failed trial
(failure_cause "robot"), never told to the optimizer: a wrong point in the
model is worse than a missing one.
A trial whose frames show no face is written after one more look, at
neutral: found there, the pose hid the face (failure_cause "pose", told to
the optimizer as a bad point); not found, the camera or the scene is at
fault (failure_cause "setup", not told). Only the face moved in between.
A frame scored but given no objective (too few people rated it in time,
failure_cause "rating") is written with its image and scores, and not told.
A trial people compared with an earlier one (objective preference,
compared_scorer.ComparedScore) is valued by the optimizer it is told to
(preference_optimizer.PreferenceProposer.tell_comparisons: its posterior
utility), before it is written, so that its line holds the value.
"""

import dataclasses
import itertools
import logging
import time
from dataclasses import dataclass, field
from typing import Any, Callable, List, Optional, Tuple

import numpy as np

from ..emotions import EMOTIONS
from .babble import MODE_BABBLE, babble_objective, strongest_emotion
from .camera_check import camera_saw_move
from .config import RunConfig
from .confirm import RULE_CONFIRMED, RULE_PREFERENCE, best_rule_record, choose_confirmed, confirm_candidates
from .objective import PREFERENCE_OBJECTIVES, RATED_OBJECTIVES, VECTOR_OBJECTIVES, objective_value
from .ports import (
    Arrival,
    FaceTaken,
    Robot,
    RobotFault,
    RobotShutdown,
    RobotUnavailable,
    RunCancelled,
    Score,
    Scorer,
    ScorerUnavailable,
    TrialInvalid,
)
from .trial_log import utc_now
from .trial_record import new_trial


class RunAborted(RuntimeError):
    """Too many trials failed in a row: something outside the loop is broken."""


def _run_config_default(name):
    """RunConfig's default of one of its settings (RunConfig is their one definition)."""
    return RunConfig.__dataclass_fields__[name].default


@dataclass
class RunSettings:
    """The loop's share of a run's settings.

    RunConfig defines them (type, default, doc line, validation) and a run builds
    these with from_config; a test may name a few and take RunConfig's defaults
    for the rest. Only the last three fields are the loop's own."""
    emotion: str
    n_trials: int = _run_config_default("n_trials")
    objective: str = _run_config_default("objective")
    return_to_neutral: bool = _run_config_default("return_to_neutral")
    settle: float = _run_config_default("settle")
    score_retries: int = _run_config_default("score_retries")
    robot_retries: int = _run_config_default("robot_retries")
    robot_retry_wait: float = _run_config_default("robot_retry_wait")
    max_consecutive_failures: int = _run_config_default("max_consecutive_failures")
    max_consecutive_hidden_faces: int = _run_config_default("max_consecutive_hidden_faces")
    on_robot_fault: str = _run_config_default("on_robot_fault")
    save_images: bool = True
    # objective "human_model": the loaded model of people's ratings (run.human_model).
    objective_model: Any = None
    # objective "mix"/"imitate": the seven-number target (RunConfig.objective_vector).
    objective_vector: Any = None
    # The last confirm_top trials of the budget re-film the best candidates by the
    # model's posterior mean (phase "confirm", confirm.py); 0: none. A run's is
    # RunConfig.confirm_trials(), its confirm_top less what the budget cannot afford.
    confirm_top: int = 0
    # babble: no target; a trial's objective is babble.babble_objective (the highest of six scores).
    mode: str = _run_config_default("mode")

    def __post_init__(self):
        if self.on_robot_fault not in ("abort", "pause"):
            raise ValueError("on_robot_fault must be abort or pause, got %r" % (self.on_robot_fault,))
        if not 0 <= int(self.confirm_top) < max(1, int(self.n_trials)):
            raise ValueError("confirm_top must be in [0, n_trials), got %r" % (self.confirm_top,))

    @classmethod
    def from_config(cls, cfg: RunConfig, objective_model=None, n_prior=0) -> "RunSettings":
        """The settings of a run of `cfg` that starts from `n_prior` earlier trials; `objective_model`
        the loaded model of objective human_model."""
        values = {f.name: getattr(cfg, f.name) for f in dataclasses.fields(cls)
                  if f.name in RunConfig.__dataclass_fields__}
        # People's ratings are turned into an objective by the rating scale's own objective.
        values["objective"] = cfg.human_objective if cfg.objective in RATED_OBJECTIVES else cfg.objective
        values.update(objective_model=objective_model, confirm_top=cfg.confirm_trials(n_prior),
                      objective_vector=cfg.objective_vector)
        return cls(**values)


@dataclass
class RunState:
    """The trials so far and which ok trial is the best."""
    trials: List[dict] = field(default_factory=list)
    best_index: int = -1
    best_objective: float = float("-inf")

    @property
    def best(self):
        """The best ok trial, or None before there is one."""
        return self.trials_by_index().get(self.best_index)

    def trials_by_index(self):
        """{trial index: trial}."""
        return {t["index"]: t for t in self.trials}

    def add(self, trial):
        """Append a trial; an ok one with a higher objective becomes the best."""
        self.trials.append(trial)
        if trial.get("status") == "ok" and trial["objective"] > self.best_objective:
            self.best_objective = trial["objective"]
            self.best_index = trial["index"]


class OptimizationRun:
    """Drives trials on a `robot` (ports.Robot; ports.PausingRobot for on_robot_fault
    "pause") scored by `score` (ports.Scorer)."""

    def __init__(self, settings, space, optimizer, robot: Robot, score: Scorer, log, neutral,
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
        self._confirm_plan = None     # the poses the confirm phase re-films, once chosen
        self.trial_in_progress = (0, [])   # (index, params) of the trial being made, for its scorer
        self._scored = None           # the trial's Score, kept when the robot fails after scoring

    # ---- resume -----------------------------------------------------------
    def restore(self, trials):
        """Tell earlier trials to the optimizer in one fit."""
        rebuild = getattr(self.optimizer, "restore_trials", None)
        if rebuild is not None:       # a preference model is fitted to the logged answers, not to values
            rebuild(trials)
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
        """Run a robot action; when the robot does not answer, pause and retry a
        bounded number of times (a fault or a lost face is not retried)."""
        for attempt in range(self.settings.robot_retries + 1):
            try:
                return action(*args)
            except (RobotFault, FaceTaken):
                raise
            except RobotUnavailable as e:
                if attempt == self.settings.robot_retries or self.should_stop():
                    raise
                self.logger.warning("robot unavailable (%s); pausing %.1f s", e, self.settings.robot_retry_wait)
                time.sleep(self.settings.robot_retry_wait)

    def _measure(self, values, timings) -> Tuple[Optional[Score], Optional[str], Arrival, Optional[List[int]]]:
        """Move, settle, score, verify: (Score, error, Arrival, measured pose).

        Raises TrialInvalid when the face did not do what it was told, and
        RobotUnavailable (after bounded retries) when the robot is gone."""
        t0 = time.monotonic()
        arrival = self._robot(self.robot.move, values)
        timings["move"] = time.monotonic() - t0
        if self.should_stop():
            raise RunCancelled()
        t0 = time.monotonic()
        not_before = self._settle(arrival.stamp)
        timings["settle"] = time.monotonic() - t0
        last_error = None
        score = None
        t0 = time.monotonic()
        for attempt in range(self.settings.score_retries + 1):
            try:
                score = self.score(not_before)
            except ScorerUnavailable as e:
                if self.should_stop():
                    raise RunCancelled() from None      # the scorer went with the stop (Ctrl-C): no retry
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
        self._scored = score
        # After scoring: the face held the pose through the frames that were scored
        # (the robot's record is read from after the last of them).
        measured = self.robot.verify(arrival, score.frame_stamp if score is not None else None)
        if score is not None and score.face_found and not camera_saw_move(values, self.neutral,
                                                                          score.change_from_neutral):
            raise TrialInvalid("the camera saw no change: the locked face crop is as at neutral (1 - correlation "
                               "%.4f) after a move of %d units from it; a frozen face whose readings say it moved?"
                               % (score.change_from_neutral,
                                  sum(abs(int(v) - int(n)) for v, n in zip(values, self.neutral))))
        return score, last_error, arrival, measured

    def _settle(self, arrived):
        """Let the face settle after arriving; frames from the returned time on show it still."""
        if self.settings.settle > 0:
            time.sleep(self.settings.settle)
        return arrived + self.settings.settle

    def _wait_neutral(self):
        """Wait for the face to be back at neutral (its arrival time; None if it
        did not get there: the next trial's own arrival check covers that)."""
        try:
            return self._robot(self.robot.wait_idle).stamp
        except TrialInvalid as e:
            self.logger.warning("the move back to neutral did not arrive: %s", e)
            return None

    def _face_found_at_neutral(self):
        """Wait for neutral and look again (after a pose showed no face)."""
        arrived = self._wait_neutral()
        if arrived is None:
            return False
        # A scorer with a locked face box checks the lock anew here (ScorerClient.face_at_neutral).
        look = getattr(self.score, "face_at_neutral", None)
        try:
            not_before = self._settle(arrived)
            return look(not_before) if look is not None else self.score(not_before).face_found
        except ScorerUnavailable:
            return False

    def _trial(self, index, params, phase, seed_label, ask_time):
        values = self.space.to_values(params)
        self.trial_in_progress, self._scored = (index, list(params)), None
        t_start = time.monotonic()
        timings = {}
        score, error, arrival, measured = None, None, None, None
        robot_error = fatal = None
        try:
            score, error, arrival, measured = self._measure(values, timings)
        except TrialInvalid as e:
            robot_error = str(e)
        except RobotUnavailable as e:      # gone, faulted or taken: the run cannot go on as it was
            robot_error, fatal = str(e), e
        timings["ask"] = ask_time
        timings["tell_previous"] = self._last_tell
        if robot_error is not None:
            score, error = None, "robot: " + robot_error
        unscored = getattr(score, "failure_cause", None) is not None
        if unscored:
            error = score.message
        ok = score is not None and score.face_found and not unscored
        face_lost = score is not None and not score.face_found
        scores = score.scores if score is not None else np.zeros(len(EMOTIONS))
        compared = getattr(score, "comparisons", None)
        preference = None
        if not ok:
            objective = None
        elif self.settings.mode == MODE_BABBLE:
            objective = babble_objective(scores)
        elif compared is not None:
            told = self.optimizer.tell_comparisons(index, params, compared, scores)
            objective, preference = told["objective"], told["preference"]
        else:
            objective = objective_value(scores, self.settings.emotion, self.settings.objective,
                                        self.settings.objective_model, self.settings.objective_vector)
        record = new_trial(
            index, phase, self.settings.emotion, params, values, scores, objective, measured=measured,
            arrival=arrival, failure=error, failure_cause="robot" if robot_error is not None else
            score.failure_cause if unscored else "setup", face_found=score is not None and score.face_found,
            backend=score.backend if score is not None else "", stamp=utc_now(), timings=timings,
            seed=seed_label)
        # Ratings, comparisons and the machine/human parts, when people score (ratings_collector.RatedScore),
        # kept when the robot failed after people answered.
        record.update(getattr(score if score is not None else self._scored, "record", None) or {})
        if preference is not None:
            record["preference"] = preference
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
        except RobotFault as e:           # on the way to neutral: handled once the trial is on disk
            fatal = e
        finally:
            self.log.append(record)       # durable before the next pose, even if the robot went away
            self.state.add(record)
        if fatal is not None:
            self.optimizer.mark_failed(params)
            self._after_robot_failure(fatal)
            return record
        moving_back = (self.settings.return_to_neutral and not face_lost
                       and self._between_trials(lambda: self.robot.start_move(self.neutral)))
        t0 = time.monotonic()
        if ok and self.settings.mode == MODE_BABBLE:
            self.optimizer.tell_scores(params, scores)        # each of the babble's optimizers values it
        elif ok:
            self.optimizer.tell(params, objective)
        elif record["failure_cause"] == "pose":
            self.optimizer.mark_face_hidden(params)
        else:
            self.optimizer.mark_failed(params)
        self._last_tell = time.monotonic() - t0
        if moving_back:
            self._between_trials(self._wait_neutral)
        return record

    def _between_trials(self, action):
        """`action()` on the robot between two trials (the one before is on disk and told);
        True once done. A fault on the way ends the run, or pauses it until cleared when it
        was told to (False: the action was cut short, the next trial starts from the face)."""
        try:
            action()
            return True
        except RobotFault as e:
            self._after_robot_failure(e)
            return False

    def _after_robot_failure(self, error):
        """A robot that is gone, faulted or taken: end the run, or pause until a
        fault is cleared when the run was told to."""
        if isinstance(error, RobotFault) and self.settings.on_robot_fault == "pause":
            self.logger.error("robot fault: %s; paused until it is cleared "
                              "(rosservice call /borfeo/clear_fault)", error)
            self.robot.wait_fault_cleared(self.should_stop)
            if self.should_stop():
                raise RunCancelled()
            self.logger.info("robot fault cleared; the run goes on")
            return
        raise error

    def _check_failure_streak(self):
        streak = list(itertools.takewhile(lambda t: t["status"] != "ok", reversed(self.state.trials)))
        setup = [t for t in streak if t.get("failure_cause") != "pose"]
        if len(setup) >= self.settings.max_consecutive_failures:
            raise RunAborted("%d trials in a row failed (last: %s)" % (len(setup), setup[0]["failure"]))
        if len(streak) >= self.settings.max_consecutive_hidden_faces:
            raise RunAborted("the face was lost at %d poses in a row although found at neutral: "
                             "check that the camera frames the whole face" % len(streak))

    def _log_progress(self, t):
        if t["status"] == "ok" and self.settings.mode == MODE_BABBLE:
            self.logger.info("trial %3d %-7s strongest %s=%.3f  highest=%.3f (trial %d)", t["index"], t["phase"],
                             strongest_emotion(t["scores"]), t["objective"], self.state.best_objective,
                             self.state.best_index)
        elif t["status"] == "ok":
            # a mix, an imitation or a preference is not the emotion's score: the log names the objective
            label = (self.settings.objective if self.settings.objective in VECTOR_OBJECTIVES + PREFERENCE_OBJECTIVES
                     else self.settings.emotion)
            self.logger.info("trial %3d %-7s %s=%.3f  best=%.3f (trial %d)", t["index"], t["phase"],
                             label, t["objective"], self.state.best_objective, self.state.best_index)
        else:
            self.logger.warning("trial %3d %-7s FAILED: %s", t["index"], t["phase"], t["failure"])

    def _next_confirm(self):
        """The next pose to re-film in the confirm phase, or None (not there yet, or done)."""
        k = int(self.settings.confirm_top)
        left = self.settings.n_trials - len(self.state.trials)
        if not k or left > k:
            return None
        trials = self.state.trials
        if self._confirm_plan is None:
            # Chosen once, when the phase starts (or resumes), from the trials before it.
            mean = getattr(self.optimizer, "posterior_mean", None)
            self._confirm_plan = confirm_candidates([t for t in trials if t.get("phase") != "confirm"], k, mean)
        done = [t["params"] for t in trials if t.get("phase") == "confirm"]
        todo = [c for c in self._confirm_plan if c not in done]
        return todo[0] if todo else None

    def confirmed_best(self):
        """(trial record, rule record) of the pose kept by the confirm phase: the
        best re-filmed mean among its candidates; None if no re-film produced a value."""
        refilms = [t for t in self.state.trials if t.get("phase") == "confirm"]
        chosen = choose_confirmed(refilms)
        if chosen is None:
            return None
        params, mean, n = chosen
        record = [t for t in refilms if t["params"] == params and t.get("status") == "ok"][-1]
        return record, best_rule_record(RULE_CONFIRMED, int(self.settings.confirm_top), mean, n)

    def preference_best(self):
        """(trials, best): a preference run's trials with each told one's objective refitted to every
        answer (the rest as logged), and (trial record, rule record) of the proposer's incumbent (the
        compared trial of the highest posterior utility, or blend), None before any answer."""
        incumbent = self.optimizer.incumbent()       # of the fit to every answer
        values = {i: self.optimizer.value_of(i) for i in self.optimizer.trials}
        trials = [dict(t, objective=values[t["index"]]) if t["index"] in values else t for t in self.state.trials]
        if incumbent is None:
            return trials, None
        record = next(t for t in trials if t["index"] == incumbent["trial"])
        return trials, (record, best_rule_record(RULE_PREFERENCE, incumbent=incumbent))

    def _spend_budget(self):
        while len(self.state.trials) < self.settings.n_trials:
            if self.should_stop():
                raise RunCancelled()
            index = len(self.state.trials)
            t0 = time.monotonic()
            confirm = self._next_confirm()
            if confirm is not None:
                params, phase, seed_label = confirm, "confirm", None
            elif self.seeds:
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

    def run(self):
        """Run the remaining budget; returns the RunState. Ends the face at neutral."""
        try:
            try:
                self._spend_budget()
            except (RobotUnavailable, ScorerUnavailable, RunAborted):
                if not self.should_stop():
                    raise
                # Asked to stop (Ctrl-C) while the robot or the scorer was being asked: the
                # stop took them (a lease not renewed, a service gone), the run did not fail.
                raise RunCancelled() from None
        except RunCancelled:
            self.logger.info("run cancelled after %d trials", len(self.state.trials))
            raise
        finally:
            try:
                self.robot.start_move(self.neutral)
                self.robot.wait_idle()
            except FaceTaken:
                pass                      # the operator has the face now
            except RobotShutdown:
                self.logger.info("shutting down: the bridge returns the face to neutral itself")
            except (RobotUnavailable, TrialInvalid) as e:
                self.logger.error("could not return the face to neutral: %s", e)
        return self.state
