"""Reading a run folder for the report: RunData, best and top trials, times, the summary table."""

import datetime
import os
import re
from dataclasses import dataclass, field
from typing import List, Optional

import numpy as np
import yaml

from borfeo_ros.analysis.run_folders import RunFolderError, load_run
from borfeo_ros.run.config import RunConfig, RunConfigError
from borfeo_ros.run.prior_runs import started_from_trials
from borfeo_ros.run.trial_record import (
    DEFAULT_MIN_DISTANCE,
    DEFAULT_TOP_K,
    TrialFileError,
    finite_number,
    is_ok,
    prototype_trial,
    read_trials_file,
    select_dissimilar,
)

BABBLE = "babble"      # a babble run's RunData.emotion: it has none (run.yaml mode babble)


class ReportError(ValueError):
    """A run folder cannot be reported on; the message names the file."""


# --------------------------------------------------------------------------
# Reading a run
# --------------------------------------------------------------------------

@dataclass
class RunData:
    """One run directory as the report reads it: run.yaml, its trials, best.yaml."""
    path: str
    name: str
    emotion: str
    meta: dict
    trials: List[dict]
    best: Optional[dict]                 # best.yaml, None when absent
    notes: List[str] = field(default_factory=list)
    outcome: Optional[dict] = None       # outcome.yaml (how the run ended), None when absent


def _optional_mapping(path, notes):
    """A YAML file's mapping; None when the file is absent or unusable (noted)."""
    if not os.path.isfile(path):
        return None
    try:
        with open(path) as f:
            data = yaml.safe_load(f)
    except yaml.YAMLError as e:
        notes.append("%s: invalid YAML (%s); ignored" % (path, e))
        return None
    if data is not None and not isinstance(data, dict):
        notes.append("%s: expected a mapping; ignored" % path)
        return None
    return data


def is_babble(run):
    """A babble run (run.yaml mode babble): no emotion, no best.yaml; its report shows what each emotion reached."""
    return run.meta.get("mode") == BABBLE


def _read_babble(run_dir, meta):
    """A babble run's folder as RunData (load_run wants an emotion; a babble run has none)."""
    run_dir = os.path.normpath(run_dir)
    try:
        trials, problem = read_trials_file(os.path.join(run_dir, "trials.jsonl"), line_numbers=True)
    except TrialFileError as e:
        raise ReportError(str(e)) from None
    notes = [problem] if problem else []
    outcome = _optional_mapping(os.path.join(run_dir, "outcome.yaml"), notes)
    return RunData(path=run_dir, name=os.path.basename(run_dir), emotion=BABBLE, meta=meta,
                   trials=sorted(trials, key=lambda t: int(t["index"])), best=None, notes=notes, outcome=outcome)


def read_run(run_dir):
    """A run folder as :class:`RunData` (a half-written last trial line is dropped and noted)."""
    meta = _optional_mapping(os.path.join(run_dir, "run.yaml"), [])
    if meta is not None and meta.get("mode") == BABBLE:
        return _read_babble(run_dir, meta)
    try:
        run = load_run(run_dir)
    except RunFolderError as e:
        raise ReportError(str(e)) from None
    trials = sorted(run.trials, key=lambda t: int(t["index"]))
    notes = list(run.notes)
    best = _optional_mapping(os.path.join(run_dir, "best.yaml"), notes)
    outcome = _optional_mapping(os.path.join(run_dir, "outcome.yaml"), notes)
    return RunData(path=run.path, name=run.name, emotion=run.emotion, meta=run.meta, trials=trials,
                   best=best, notes=notes, outcome=outcome)


def best_so_far(trials):
    """(indices, objective or nan, best so far or nan), in index order."""
    idx = np.array([int(t["index"]) for t in trials], dtype=int)
    obj = np.array([float(t["objective"]) if is_ok(t) else np.nan for t in trials], dtype=float)
    best = np.full(len(obj), np.nan)
    cur = -np.inf
    for i, y in enumerate(obj):
        if np.isfinite(y) and y > cur:
            cur = y
        best[i] = cur if np.isfinite(cur) else np.nan
    return idx, obj, best


def top_trials(run, k=DEFAULT_TOP_K, min_distance=DEFAULT_MIN_DISTANCE):
    """The best dissimilar trials: best.yaml's top_k when present, else select_dissimilar."""
    by_index = {int(t["index"]): t for t in run.trials}
    if run.best and isinstance(run.best.get("top_k"), list) and run.best["top_k"]:
        out = []
        for entry in run.best["top_k"][:k]:
            t = by_index.get(int(entry.get("index", -1))) if isinstance(entry, dict) else None
            if t is None:
                run.notes.append("best.yaml: top_k trial %r is not in trials.jsonl"
                                 % (entry.get("index") if isinstance(entry, dict) else entry))
                continue
            out.append(t)
        if out:
            return out
    return select_dissimilar(run.trials, k, min_distance)


def best_trial(run):
    """best.yaml's best trial when it is in trials.jsonl, else the ok trial with the highest objective."""
    by_index = {int(t["index"]): t for t in run.trials}
    if run.best and "index" in run.best:
        try:
            t = by_index.get(int(run.best["index"]))
        except (TypeError, ValueError):
            t = None
        if t is not None:
            return t
    return observed_best(run.trials)


def observed_best(trials):
    """The ok trial with the highest objective (the first of equals), else None."""
    ok = [t for t in trials if is_ok(t)]
    return max(ok, key=lambda t: float(t["objective"])) if ok else None


def counted(n, noun):
    """"1 trial", "3 trials"."""
    return "%d %s%s" % (n, noun, "" if n == 1 else "s")


def confirmed_best(run):
    """(objective, trial index, rule record) of the best best.yaml keeps by the confirm phase's rule
    (the pose's re-filmed mean), else None: the run's best is then its best observed trial."""
    rule = (run.best or {}).get("rule") or {}
    t = best_trial(run)
    if rule.get("rule") != "confirmed" or t is None or not finite_number(run.best.get("objective")):
        return None
    return float(run.best["objective"]), int(t["index"]), rule


# A UTC offset without a colon (strftime's %z, run.yaml's started): Python 3.8's fromisoformat wants +01:00.
_OFFSET = re.compile(r"([+-]\d\d)(\d\d)$")


def _parse_stamp(s):
    if not isinstance(s, str) or not s:
        return None
    try:
        return datetime.datetime.fromisoformat(_OFFSET.sub(r"\1:\2", s.replace("Z", "+00:00")))
    except ValueError:
        return None


def run_times(trials):
    """dict: wall (first to last trial stamp, s), busy (sum of per-trial timings, s), per-key means."""
    stamps = [d for d in (_parse_stamp(t.get("stamp")) for t in trials) if d is not None]
    wall = (max(stamps) - min(stamps)).total_seconds() if len(stamps) >= 2 else None
    busy, means, have = 0.0, {}, False
    for t in trials:
        tm = t.get("timings")
        if not isinstance(tm, dict):
            continue
        have = True
        if finite_number(tm.get("trial")):
            busy += float(tm["trial"]) + sum(float(tm[k]) for k in ("ask", "tell") if finite_number(tm.get(k)))
        else:
            busy += sum(float(v) for k, v in tm.items() if k != "tell_previous" and finite_number(v))
        for k, v in tm.items():
            if finite_number(v) and k != "tell_previous":
                means.setdefault(k, []).append(float(v))
    return dict(wall=wall, busy=busy if have else None,
                means={k: float(np.mean(v)) for k, v in means.items()})


def summary(run):
    """The summary table's fields of one run."""
    ok = [t for t in run.trials if is_ok(t)]
    best = best_trial(run)
    confirmed = confirmed_best(run)
    observed = observed_best(run.trials)
    proto = prototype_trial(run.trials)
    if proto is None and run.best and isinstance(run.best.get("prototype"), dict):
        proto = {"index": run.best["prototype"].get("index"), "objective": run.best["prototype"].get("objective")}
    scorer = run.meta.get("scorer") or {}
    if not isinstance(scorer, dict):
        scorer = {"backend": str(scorer)}
    robot = run.meta.get("robot") or {}
    if not isinstance(robot, dict):
        robot = {"name": str(robot)}
    times = run_times(run.trials)
    phases = {}
    for t in run.trials:
        phases[t.get("phase", "?")] = phases.get(t.get("phase", "?"), 0) + 1
    return dict(
        run=run.name, emotion=run.emotion, trials=len(run.trials), failed=len(run.trials) - len(ok),
        phases=phases, n_trials_planned=run.meta.get("n_trials"),
        # best.yaml's rule: a confirmed best is valued at its re-filmed mean, not at one lucky frame
        best_objective=confirmed[0] if confirmed else float(best["objective"]) if best is not None else None,
        best_index=int(best["index"]) if best is not None else None,
        best_rule=confirmed[2] if confirmed else None,
        observed_best_objective=float(observed["objective"]) if observed is not None else None,
        observed_best_index=int(observed["index"]) if observed is not None else None,
        outcome=(run.outcome or {}).get("outcome"), outcome_message=(run.outcome or {}).get("message"),
        started=run_started(run),
        prototype_objective=(float(proto["objective"]) if proto is not None and finite_number(proto.get("objective"))
                             else None),
        prototype_index=proto.get("index") if proto is not None else None,
        wall_time=times["wall"], busy_time=times["busy"], timing_means=times["means"],
        scorer=scorer.get("backend"), scorer_version=scorer.get("version"),
        robot=robot.get("name"), robot_sha256=robot.get("sha256"),
        space=run.meta.get("space"), antagonists=run.meta.get("antagonists"),
        objective=run.meta.get("objective", "target"), seed=run.meta.get("seed"),
        n_initial=planned_initial(run.meta), kappa=run.meta.get("kappa"),
        acquisition=run.meta.get("acquisition", "ucb"), acquisition_name=acquisition_name(run.meta),
        optimizer=optimizer_description(run.meta))


def planned_initial(meta):
    """The space-filling trials the run planned (RunConfig.initial_trials: none when a self-model of
    earlier trials was the prior mean); run.yaml's n_initial when its settings cannot be read."""
    try:
        cfg = RunConfig.from_stored(meta)
    except (RunConfigError, TypeError, ValueError):
        return meta.get("n_initial")
    return cfg.initial_trials(started_from_trials(meta))


def run_started(run):
    """When a run started, as seconds since the epoch: run.yaml's ``started``, else the
    ``<emotion>_<YYYYmmdd-HHMMSS>`` of its folder name, else its first trial's stamp; None if none says."""
    started = run.meta.get("started")
    candidates = [started if isinstance(started, datetime.datetime)      # YAML reads a bare timestamp as one
                  else _parse_stamp(started)]
    try:
        candidates.append(datetime.datetime.strptime(run.name.rsplit("_", 1)[-1], "%Y%m%d-%H%M%S"))
    except ValueError:
        pass
    candidates.extend(_parse_stamp(t.get("stamp")) for t in run.trials[:1])
    for d in candidates:
        if d is not None:
            return d.timestamp()
    return None


# run.yaml's acquisition setting, as the report names it (RunConfig's in earlier versions; a run of
# LogEI keeps it, and its report says so).
ACQUISITION_NAMES = {"ucb": "GP-UCB", "logei": "LogEI"}


def acquisition_name(meta):
    """What proposed a run's model trials (a run.yaml from before the setting: GP-UCB)."""
    acquisition = meta.get("acquisition", "ucb")
    return ACQUISITION_NAMES.get(acquisition, str(acquisition))


def optimizer_description(meta):
    """How a run's model trials were proposed, from its run.yaml (settings it
    predates: what such a run did, RunConfig's `before`)."""
    if meta.get("acquisition", "ucb") == "logei":
        return "log expected improvement (LogEI), searched from the best points seen"
    search = ("searched from the best points seen and the bounds" if meta.get("acq_search") == "local"
              else "skopt LCB")
    text = "%s (%s), kappa %s" % (acquisition_name(meta), search, meta.get("kappa"))
    every = meta.get("thompson_every") or 0
    if every:
        text += ", 1 in %s exploring proposals a Thompson draw" % every
    return text
