"""One run from its settings to its outcome, without ROS.

optimizer_node is the ROS wiring around a Runner: it reads the parameters,
checks the controller, camera and scorer, takes the face and serves the
goals; the Runner decides everything else.

    runner = Runner(base_config, robot, runs_root, library_at)
    plan = runner.prepare(emotion="sadness")        # RunConfigError: refused, nothing written
    result = runner.run(plan, robot_port, scorer_port, should_stop)
    raise SystemExit(result.exit_status)

`prepare` checks what needs no robot: the settings, the run to resume (under
the runs root, its own settings kept), the earlier runs to warm start from
(~prior) and the model of people's ratings (objective human_model).
`run` opens the run directory (run.yaml), seeds and builds the optimizer,
spends the budget through run.loop, and finishes: best.yaml, the expression
library (changed only when the run earned it: results.library_decision),
summary.md, the report (a callable: the node's writes it with another
process) and outcome.yaml, whose exit status a one-run node exits with.
"""

import logging
import os
import platform
import time
from dataclasses import dataclass, field
from typing import Any, Callable, List, Optional, Sequence

import yaml

from .. import __version__
from ..files import folder_problem, write_shared_file
from ..robot.expressions import ExpressionError
from ..robot.space import ParameterSpace
from . import babble
from .compared_scorer import ComparedScorer
from .config import PRIOR_AUTO, PRIOR_NONE, RunConfig, RunConfigError
from .human_model import HumanModelError, load_human_model, run_record
from .loop import OptimizationRun, RunAborted, RunSettings
from .objective import MODEL_OBJECTIVES, OBJECTIVES, PREFERENCE_OBJECTIVES, RATED_OBJECTIVES, VECTOR_OBJECTIVES
from .optimizer import ExpressionOptimizer
from .ports import RobotUnavailable, RunCancelled, ScorerUnavailable, TrialInvalid
from .preference_optimizer import PreferenceProposer
from .prior_check import PRIOR_CHECK, PRIOR_DROPPED, PriorWatch
from .prior_mean import self_model_prior
from .prior_runs import PriorTrials, load_prior_trials, scan_runs, split_dirs, started_from_trials, subsample
from .ratings_collector import RatedScorer
from .results import PRIOR_BEST_SEED, best_record, library_decision, save_to_library, summary_text
from .self_model import SelfModel
from .trial_log import RUN, RunLog, read_run_config

# The exit status of a one-run node for each outcome (also in outcome.yaml): scripts can tell how a run ended.
EXIT = {"done": 0, "failed": 1, "refused": 2, "cancelled": 3}
OUTCOME = "outcome.yaml"
# What ends a run before its first trial: a refused setting, or a robot or scorer that failed a check.
SETUP_ERRORS = (RunConfigError, RobotUnavailable, ScorerUnavailable, TrialInvalid)
# More earlier trials than this told to the run's GP: a warning (each fit grows with their cube).
SLOW_PRIOR_TRIALS = 300


def outcome_of(error: BaseException) -> str:
    """The outcome of a run that `error` (one of SETUP_ERRORS) ended before its trials:
    refused for a setting, failed for a robot or a scorer."""
    return "refused" if isinstance(error, RunConfigError) else "failed"


@dataclass(frozen=True)
class ScorerIdentity:
    """The scorer a run is scored by, as it says (None: it has not said)."""
    backend: Optional[str] = None
    version: Optional[str] = None

    @property
    def label(self) -> str:
        """'backend version', as summary.md and the library's entries name it."""
        return "%s %s" % (self.backend or "?", self.version or "?")

    def record(self) -> dict:
        """run.yaml's scorer mapping."""
        return {"backend": self.backend or "unknown", "version": self.version or "unknown"}


@dataclass
class Plan:
    """A run that passed every check that needs no robot."""
    cfg: RunConfig
    warnings: List[str]
    model: Any = None          # objective human_model: the loaded model
    run_dir: str = ""          # resume: the run to continue
    stored: Any = None         # resume: its run.yaml
    prior: Any = None          # ~prior: the earlier runs' trials (PriorTrials)

    @property
    def earlier_trials(self) -> int:
        """How many earlier trials the run's phases are planned with: a new run's prior; a resumed
        run's as its run.yaml says (also when it dropped them since, on a changed face)."""
        if self.stored is not None:
            return started_from_trials(self.stored)
        return len(self.prior) if self.prior is not None else 0


@dataclass
class RunResult:
    """How a run ended: what outcome.yaml says, and the best trial's record for the node's result."""
    outcome: str               # done, failed or cancelled (EXIT)
    message: str
    run_dir: str
    trials_done: int
    best: Optional[dict] = None        # best.yaml's record (results.best_record), None: no trial succeeded
    best_trial: Optional[dict] = None  # the best observed ok trial's record
    saved: List[str] = field(default_factory=list)   # the library names the run saved
    reached: dict = field(default_factory=dict)      # a babble run: babble.reached_record
    why: str = ""              # why the library changed or did not
    report: str = ""           # the report's index.html, '' when not written

    @property
    def exit_status(self) -> int:
        """The exit status of a one-run node."""
        return EXIT[self.outcome]

    @property
    def success(self) -> bool:
        """The run finished its budget with a best (a babble run: with an ok trial)."""
        return self.outcome == "done" and (self.best is not None or bool(self.reached))


class RunEvents:
    """What a runner says while a run goes on (optimizer_node's RunStatus publishes it); silent here."""

    def running(self, run_dir: str, trials_done: int = 0) -> None:
        """The run directory is open; `trials_done` earlier trials (a resume)."""

    def writing_report(self, trials_done: int, record: Optional[dict]) -> None:
        """The trials are over; the report is being written."""

    def ended(self, outcome: str, message: str, report: str = "", record: Optional[dict] = None) -> None:
        """The run ended (outcome.yaml is written)."""


def package_versions() -> dict:
    """The versions of what a run's numbers depend on, for run.yaml."""
    import numpy
    import sklearn
    import skopt
    return {"borfeo": __version__, "python": platform.python_version(), "numpy": numpy.__version__,
            "scikit-optimize": skopt.__version__, "scikit-learn": sklearn.__version__}


def prior_settings(cfg: RunConfig, scorer: ScorerIdentity = ScorerIdentity()) -> dict:
    """What an earlier run must share with a run of `cfg` scored by `scorer` (prior_runs.mismatches);
    the scorer only when it has said its backend."""
    settings = {"space": cfg.space, "antagonists": cfg.antagonists, "face_lock": cfg.face_lock,
                "objective": cfg.objective, "human_objective": cfg.human_objective}
    if cfg.objective in VECTOR_OBJECTIVES:
        settings["vector"] = list(cfg.objective_vector)     # mix's weights, imitate's profile
    if scorer.backend:
        settings["scorer"] = scorer.record()
    return settings


def seeds_for(cfg: RunConfig, library, space=None, prior=None) -> list:
    """[(label, values)] the run evaluates first: the emotion's prototype, the saved earlier best and,
    with a warm start (`prior` told over `space`), the earlier trial of the highest value for this
    run, each once (a babble run: the six prototypes). The warm start's best is filmed early: a
    model told hundreds of earlier trials explores where it is unsure before it goes back to where
    they were best, and on today's face that pose may already be the run's answer."""
    if cfg.babble:
        return babble.prototype_seeds(library) if cfg.seed_with_prototype else []
    seeds = []
    if cfg.seed_with_prototype and cfg.emotion != "neutral":
        seeds.append(("prototype", library.get("prototype_" + cfg.emotion)))
    if cfg.seed_with_best and "borfeo_" + cfg.emotion in library.names():
        seeds.append(("earlier_best", library.get("borfeo_" + cfg.emotion)))
    best = prior.best_point() if cfg.seed_with_best and prior is not None and space is not None else None
    if best is not None and all(space.from_values(v) != best for _, v in seeds):
        seeds.append((PRIOR_BEST_SEED, space.to_values(best)))
    return seeds


def face_box_to_keep(plan) -> Optional[list]:
    """The locked face box a run should score in when today's neutral agrees with it: a resumed
    run's own, else the one most of the earlier trials it starts from were scored in (None: none),
    so that their scores and the run's are of the same crop."""
    if plan.stored is not None:
        box = plan.stored.get("face_box_locked")
        return list(box) if box else None
    return plan.prior.face_box() if plan.prior is not None else None


def photo_profile(cfg: RunConfig, score_photo) -> RunConfig:
    """objective imitate photo:=FILE: `cfg` with the photo's seven scores (score_photo(path)) as its
    profile; refused when the file is missing, unreadable or shows no face, or a profile is given too."""
    if not cfg.photo or cfg.objective != "imitate":
        return cfg                   # validate refuses a photo of another objective
    path = os.path.expanduser(cfg.photo)
    if cfg.profile:
        raise RunConfigError("photo %r and profile %r both given: the photo's scores are the profile; give "
                             "one of them" % (cfg.photo, cfg.profile))
    if not os.path.isfile(path):
        raise RunConfigError("photo %s: no such file" % path)
    if score_photo is None:
        raise RunConfigError("photo %s: no scorer to score it" % path)
    try:
        scores = [float(v) for v in score_photo(path)]
    except ValueError as e:
        raise RunConfigError("photo %s: %s" % (path, e)) from None
    return cfg.with_changes(photo=path, profile=",".join("%.4f" % v for v in scores))


def write_outcome(result: RunResult) -> None:
    """outcome.yaml in the run directory: how the run ended, for scripts and for the next person."""
    record = result.best
    data = {"outcome": result.outcome, "exit_status": result.exit_status, "message": result.message,
            "trials_done": result.trials_done,
            "best": None if record is None else {"objective": record["objective"], "trial": record["index"]},
            "library": {"saved": result.saved, "why": result.why}, "report": result.report,
            **({"reached": {e: {"score": r["score"], "trial": r["trial"]} for e, r in result.reached.items()}}
               if result.reached else {}),
            "finished": time.strftime("%Y-%m-%dT%H:%M:%S%z")}
    write_shared_file(os.path.join(result.run_dir, OUTCOME), lambda f: yaml.safe_dump(data, f, sort_keys=False))


class Runner:
    """Runs of one robot under one runs root, with the node's settings as `base`.

    `library_at(root)` is the expression library of a runs root (the node's
    adds ~expression_file); `logger` has info, warning and error (%-style)."""

    def __init__(self, base: RunConfig, robot, runs_root: str, library_at: Callable[[str], Any],
                 allow_resume_outside: bool = False, logger=None):
        base.validate()
        problem = folder_problem(runs_root)
        if problem:
            raise RunConfigError("runs_root %s: %s; runs_root:= a folder this user can write" % (runs_root, problem))
        self.base = base
        self.robot = robot
        self.runs_root = runs_root
        self.library_at = library_at
        self.allow_resume_outside = allow_resume_outside
        self.logger = logger or logging.getLogger("borfeo.run")

    # ---- before anything moves -------------------------------------------------
    def prepare(self, emotion="", n_trials=0, n_initial=0, seed=None, resume_dir="", extend_to=0,
                scorer: ScorerIdentity = ScorerIdentity(), mode="",
                score_photo: Optional[Callable[[str], Sequence[float]]] = None, objective="", mix="",
                profile="") -> Plan:
        """Check the settings, the resume directory, the earlier runs and the model file
        (made for `scorer`); RunConfigError says what is refused. Nothing moves, nothing is written.
        `mode` '' is the node's own (~mode), a goal's may name optimize or babble; a goal's
        `objective`, `mix` and `profile` ('' the node's) replace the node's together. A new run of
        objective imitate with ~photo takes its profile from `score_photo(path)` (the run's
        scorer: seven scores; ValueError when the file cannot be read or shows no face)."""
        asked = self.base.with_changes(mode=mode or None, emotion=emotion or None, n_trials=n_trials or None,
                                       n_initial=n_initial or None, seed=seed)
        if objective:
            # A goal's target is its own: the node's mix, profile or photo (and the emotion they named)
            # belong to the node's objective.
            asked = asked.with_changes(objective=objective, mix=mix, profile=profile, photo="", emotion=emotion)
        if asked.babble and not self.base.babble:
            # A babble goal to a node that serves emotion runs: the node's warm start is for those.
            asked.prior = PRIOR_NONE
            if asked.objective not in OBJECTIVES:
                asked.objective = "target"
            asked.mix = asked.profile = ""
        if resume_dir:
            run_dir = self.resume_dir(resume_dir)
            stored = read_run_config(run_dir)
            cfg = self.base.resumed(RunConfig.from_stored(stored), asked, extend_to)
        else:
            if not asked.emotion and not asked.babble and asked.objective not in VECTOR_OBJECTIVES:
                raise RunConfigError("no emotion given (emotion:=sadness, or a goal's emotion; mode:=babble "
                                     "needs none)")
            if extend_to:
                raise RunConfigError("extend_to lengthens a resumed run; a new run takes n_trials")
            run_dir, stored, cfg = "", None, photo_profile(asked, score_photo)
        warnings = cfg.validate()
        model = self.human_model(cfg, scorer)
        plan = Plan(cfg, warnings, model, run_dir, stored, self.prior_trials(cfg, run_dir, stored, scorer, model))
        if plan.earlier_trials:
            plan.warnings = cfg.validate(plan.earlier_trials)      # the budget of a run that starts from them
        return plan

    def resume_dir(self, path: str) -> str:
        """The real path of a run to resume; refused outside the runs root unless allowed."""
        run_dir = os.path.realpath(os.path.expanduser(path))
        root = os.path.realpath(self.runs_root)
        if not self.allow_resume_outside and os.path.commonpath([run_dir, root]) != root:
            raise RunConfigError("resume %s is not under the runs root %s (~allow_resume_outside_runs_root:=true "
                                 "allows it)" % (run_dir, root))
        return run_dir

    def prior_trials(self, cfg: RunConfig, run_dir: str = "", stored: Optional[dict] = None,
                     scorer: ScorerIdentity = ScorerIdentity(), model=None) -> PriorTrials:
        """~prior: the earlier runs' trials (of any emotion, valued for this run's), at most
        ~prior_max_trials of them (prior_runs.subsample); refused when a named run does not match
        this one; the scorer is compared once it has said what it is. auto scans the runs root:
        every compatible run, a skipped one noted. A resumed run takes the runs it was started
        with (auto would find newer ones), and none once the run dropped them (a changed face)."""
        source = cfg.prior_source
        # people's answers are the model of a preference run, and no earlier run has this run's
        if cfg.objective in PREFERENCE_OBJECTIVES or source == PRIOR_NONE or (stored or {}).get(PRIOR_DROPPED):
            return PriorTrials()
        settings = prior_settings(cfg, scorer)
        told = ((stored or {}).get("prior_trials") or {}).get("runs")
        if run_dir and told is not None:
            dirs, strict = [r["dir"] for r in told if r.get("used")], False
        elif source == PRIOR_AUTO:
            dirs, strict = scan_runs(self.runs_root, exclude=[run_dir]), False
        else:
            dirs, strict = split_dirs(cfg.prior), True
        space = ParameterSpace(self.robot, cfg.space, cfg.antagonists)
        try:
            prior = load_prior_trials(dirs, cfg.emotion, self.robot.sha256, space, settings, strict=strict,
                                      model=model)
        except ValueError as e:
            raise RunConfigError("~prior: %s" % e) from None
        return subsample(prior, cfg.prior_max_trials, space, seed=cfg.seed)

    @staticmethod
    def human_model(cfg: RunConfig, scorer: ScorerIdentity = ScorerIdentity()):
        """objective human_model: the model of people's ratings, refused if made for another scorer
        (None for the other objectives)."""
        if cfg.objective not in MODEL_OBJECTIVES:
            return None
        if not cfg.human_model:
            raise RunConfigError("objective human_model needs ~human_model:=FILE (from rosrun borfeo fit_human_model)")
        try:
            return load_human_model(os.path.expanduser(cfg.human_model), backend=scorer.backend,
                                    version=scorer.version)
        except HumanModelError as e:
            raise RunConfigError("~human_model: %s" % e) from None

    # ---- a run ------------------------------------------------------------------
    def run(self, plan: Plan, robot, score, should_stop: Callable[[], bool] = lambda: False,
            on_trial: Callable[[dict, Any], None] = lambda record, state: None, events: RunEvents = RunEvents(),
            face_box=None, ratings=None, comparisons=None, scorer: ScorerIdentity = ScorerIdentity(),
            report: Callable[[str], str] = lambda run_dir: "") -> RunResult:
        """Run `plan` on `robot` (ports.Robot) scored by `score` (ports.Scorer) until its budget
        is spent, `should_stop()` or a failure; then finish it (RunResult, outcome.yaml).

        `face_box` is the box the scorer locked at the pre-flight (run.yaml keeps it);
        `ratings` the RatingCollector people rate through (objective human or blend);
        `comparisons` the ComparisonCollector people choose through (objective preference or preference_blend);
        `report(run_dir)` writes the report and returns its path ('' when not written)."""
        cfg = plan.cfg
        log, earlier = self._open_log(plan, face_box, scorer)
        events.running(log.run_dir, len(earlier))
        # The library of the runs root that holds the run (a resumed run's own).
        library = self.library_at(os.path.dirname(log.run_dir))
        space = ParameterSpace(self.robot, cfg.space, cfg.antagonists)
        seeds = seeds_for(cfg, library, space, plan.prior)
        for w in cfg.budget_warnings(len(seeds), plan.earlier_trials):
            if w not in plan.warnings:       # those counted the prototype alone; an earlier best is a seed too
                self.logger.warning("optimizer: %s", w)
        if cfg.babble:
            # each emotion's search is the launch's optimizer, without its exploiting steps
            optimizer = babble.BabbleProposer(
                space, seed=cfg.seed, search_after=len(seeds) + cfg.babble_space_filling,
                make_optimizer=lambda: ExpressionOptimizer(space, seed=cfg.seed, **dict(cfg.optimizer_options(),
                                                                                    **babble.SEARCH_OPTIONS)))
        elif cfg.objective in PREFERENCE_OBJECTIVES:
            optimizer = PreferenceProposer(space, cfg.emotion, cfg.objective, cfg.preference_partner,
                                           cfg.preference_weight, seed=cfg.seed)
        else:
            optimizer = ExpressionOptimizer(space, seed=cfg.seed, n_seeds=len(seeds), **cfg.optimizer_options())
        watch = self._warm_start(plan, optimizer, log)
        if watch is not None:
            on_trial = self._checked(watch, on_trial)
        if cfg.objective in RATED_OBJECTIVES:
            score = RatedScorer(ratings, score, cfg.emotion, cfg.objective, cfg.human_weight, cfg.min_raters,
                                cfg.rating_timeout or None, cfg.rate_all_emotions, objective=cfg.human_objective,
                                trial_index=lambda: len(loop.state.trials), should_stop=should_stop)
        elif cfg.objective in PREFERENCE_OBJECTIVES:
            score = ComparedScorer(comparisons, score, optimizer, log, cfg.emotion, cfg.objective, cfg.min_raters,
                                   cfg.rating_timeout or None, trial=lambda: loop.trial_in_progress,
                                   images=lambda j: loop.state.trials_by_index()[j].get("image") or "",
                                   should_stop=should_stop)
        settings = RunSettings.from_config(cfg, plan.model, plan.earlier_trials)
        loop = OptimizationRun(settings, space, optimizer, robot, score, log, self.robot.neutral, seeds=seeds,
                               logger=self.logger, should_stop=should_stop, on_trial=on_trial)
        if earlier:
            loop.restore(earlier)
            for t in earlier if watch is not None else ():
                watch.observe(t)
            self.logger.info("resume: %d earlier trials told to the optimizer in one fit; %d to go",
                             len(earlier), max(0, cfg.n_trials - len(earlier)))
        if cfg.babble:
            self.logger.info("babbling: %d trials (%d prototypes, then a Sobol sequence of seed %d) in the %s "
                             "space (%d dims), run %s", cfg.n_trials, len(seeds), cfg.seed, space.name,
                             space.n_dims, log.run_dir)
        else:
            target = cfg.emotion if cfg.objective not in VECTOR_OBJECTIVES else "%s (objective %s)" % (
                cfg.emotion, cfg.objective)
            self.logger.info("optimizing %s: %d trials (%d initial) in the %s space (%d dims), run %s",
                             target, cfg.n_trials, cfg.initial_trials(plan.earlier_trials), space.name, space.n_dims,
                             log.run_dir)
        started = time.monotonic()
        outcome, message = "done", ""
        try:
            loop.run()
        except RunCancelled:
            outcome, message = "cancelled", "cancelled after %d trials" % len(loop.state.trials)
        except (RobotUnavailable, ScorerUnavailable, RunAborted) as e:
            outcome, message = "failed", "stopped after %d trials: %s" % (len(loop.state.trials), e)
            self.logger.error("optimizer: %s", message)
        return self._finish(loop, log, library, cfg, time.monotonic() - started, outcome, message, events,
                            scorer, report)

    def _warm_start(self, plan, optimizer, log) -> Optional[PriorWatch]:
        """Tell the earlier runs' trials first and say what the run starts from; the PriorWatch
        that tests them against the run's own first trials (None: nothing told, or no test)."""
        prior, cfg = plan.prior, plan.cfg
        for r in (prior.skipped_runs() if prior is not None else ()):
            self.logger.info("warm start: skipped %s: %s", r["dir"], r["skipped"])
        if prior is None or not len(prior):
            if cfg.prior_source != PRIOR_NONE and not (plan.stored or {}).get(PRIOR_DROPPED):
                self.logger.info("cold start: no compatible earlier run")
            return None
        available = prior.record()["available"]
        runs = prior.used_runs()
        of = "%d trials of %d earlier run%s%s" % (len(prior), runs, "" if runs == 1 else "s", "" if available == len(
            prior) else " (%d available; ~prior_max_trials %d)" % (available, cfg.prior_max_trials))
        told = cfg.warm_start_used == "told"
        if told:
            optimizer.warm_start(prior.xs, prior.ys, prior.hidden)
            self.logger.info("warm start: %s told to the model first", of)
        else:
            started = time.monotonic()
            model = SelfModel(prior.xs, prior.scores, optimizer.space.bounds, seed=cfg.seed)
            optimizer.warm_start(prior.xs, prior.ys, prior.hidden, prior_mean=self_model_prior(
                model, optimizer.warp, cfg.emotion, cfg.objective, cfg.objective_vector, plan.model))
            self.logger.info("warm start: a self-model of %s is the model's prior mean (fitted in %.1f s)", of,
                             time.monotonic() - started)
        if told and len(prior) > SLOW_PRIOR_TRIALS:
            self.logger.warning("warm start: %d earlier trials make every model fit slow (its cost grows with "
                                "their cube: docs/benchmarks.md, What the earlier trials cost); a smaller "
                                "~prior_max_trials", len(prior))
        if not cfg.prior_check_after or (plan.stored or {}).get(PRIOR_CHECK):
            return None

        def verdict(v, index):
            if v.changed:
                self.logger.warning("warm start dropped after trial %d: the face answers otherwise than the "
                                    "earlier runs say (%s); the model goes on from this run's own trials",
                                    index, v.describe())
                log.update_config(**{PRIOR_CHECK: v.record(), PRIOR_DROPPED: index})
            else:
                self.logger.info("warm start kept: %s", v.describe())
                log.update_config(**{PRIOR_CHECK: v.record()})
        return PriorWatch(optimizer, cfg.prior_check_after, verdict)

    @staticmethod
    def _checked(watch, on_trial):
        """on_trial with the warm start's test first (it may drop the earlier trials before the next ask)."""
        def checked(record, state):
            watch.observe(record)
            on_trial(record, state)
        return checked

    def _open_log(self, plan, face_box, scorer):
        """(RunLog, earlier trials): the resumed run's, its plan lengthened by extend_to, or a new one."""
        if plan.run_dir:
            log, _, trials, problem = RunLog.resume(plan.run_dir)
            if problem:
                self.logger.warning("resume: %s", problem)
            if plan.cfg.n_trials != plan.stored.get("n_trials"):
                plan.stored["n_trials"] = plan.cfg.n_trials       # extend_to: the run's new plan
                write_shared_file(os.path.join(plan.run_dir, RUN),
                                  lambda f: yaml.safe_dump(plan.stored, f, sort_keys=False))
            return log, trials
        robot = self.robot
        ctl = robot.controller
        stored = dict(plan.cfg.to_dict(),
                      robot={"name": robot.name, "file": robot.source, "sha256": robot.sha256,
                             # Whether arrival is measured (feedback) or assumed (open loop).
                             "feedback": ctl.feedback, "return_topic": ctl.return_topic,
                             "arrival_tolerance": max(robot.arrival_tolerance.values()),
                             "speed_limit": min(robot.speed_limits.values())},
                      scorer=scorer.record(), versions=package_versions(),
                      started=time.strftime("%Y-%m-%dT%H:%M:%S%z"), face_box_locked=face_box)
        if plan.prior is not None and (plan.prior.runs or plan.cfg.prior_source != PRIOR_NONE):
            # a cold start of prior auto too: no runs
            stored["prior_trials"] = dict(plan.prior.record(), used_as=plan.cfg.warm_start_used)
        if plan.model is not None:
            stored["human_model_record"] = run_record(plan.model)
        return RunLog.open_new(self.runs_root, babble.MODE_BABBLE if plan.cfg.babble else plan.cfg.emotion,
                               stored), []

    def _finish(self, loop, log, library, cfg, elapsed, outcome, message, events, scorer, report):
        """best.yaml, the library decision, summary.md, the report and outcome.yaml."""
        if cfg.babble:
            return self._finish_babble(loop, log, elapsed, outcome, message, events, scorer, report)
        trials = loop.state.trials
        if cfg.objective in PREFERENCE_OBJECTIVES:
            # the incumbent, and the runners-up ranked by their utility refitted to every answer
            ranked, chosen = loop.preference_best()
        else:
            ranked, chosen = trials, loop.confirmed_best() if loop.settings.confirm_top else None
        record = best_record(ranked, cfg.emotion, cfg.top_k, cfg.min_distance, chosen)
        result = RunResult(outcome, message, log.run_dir, len(trials), best=record, best_trial=loop.state.best
                           if cfg.objective not in PREFERENCE_OBJECTIVES or chosen is None else chosen[0])
        if record is not None:
            log.write_best(record)
            save, result.why = library_decision(library, record, outcome, cfg.save, scorer.label,
                                                cfg.library_objective, cfg.library_name)
            if save:
                try:
                    result.saved = save_to_library(library, record, log.run_dir, scorer.label,
                                                   cfg.library_objective, cfg.library_name)
                except (ExpressionError, OSError) as e:
                    result.why = "could not save: %s" % e
            self.logger.info("best %s = %.3f (trial %d); library: %s", cfg.emotion, record["objective"],
                             record["index"], "saved as %s (%s)" % (", ".join(result.saved), result.why)
                             if result.saved else "unchanged, %s" % result.why)
        log.write_text("summary.md", summary_text(trials, record, cfg.emotion, elapsed, scorer.label,
                                                    self.robot.controller.feedback))
        result.message = message or "%d trials; best %.3f" % (
            len(trials), record["objective"] if record else float("nan"))
        return self._report_and_end(result, record, events, report)

    def _finish_babble(self, loop, log, elapsed, outcome, message, events, scorer, report):
        """A babble run's end: no best.yaml and no library (no target); reached.yaml (per emotion
        the highest score and its trial), summary.md, the report and outcome.yaml."""
        trials = loop.state.trials
        result = RunResult(outcome, message, log.run_dir, len(trials), best_trial=loop.state.best,
                           why="a babble run has no target: nothing is saved to the expression library")
        result.reached = babble.reached_record(trials)
        write_shared_file(os.path.join(log.run_dir, "reached.yaml"),
                          lambda f: yaml.safe_dump(result.reached, f, sort_keys=False))
        log.write_text("summary.md", babble.summary_text(trials, result.reached, elapsed, scorer.label,
                                                           self.robot.controller.feedback))
        ok = sum(1 for t in trials if t.get("status") == "ok")
        result.message = message or "%d trials (%d ok); highest: %s" % (len(trials), ok, ", ".join(
            "%s %.3f" % (e, r["score"]) for e, r in result.reached.items() if e in babble.TARGETS) or "none")
        return self._report_and_end(result, None, events, report)

    def _report_and_end(self, result, record, events, report):
        """outcome.yaml, then the report (whose pages show how the run ended), then outcome.yaml
        again with the report's path; the events and the log say the run ended."""
        events.writing_report(result.trials_done, record)
        write_outcome(result)
        result.report = report(result.run_dir)
        if result.report:
            write_outcome(result)
        events.ended(result.outcome, result.message, result.report, record)
        self.logger.info("run %s: %s (%s)", result.outcome, result.message, result.run_dir)
        return result
