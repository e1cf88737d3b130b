"""Reading optimizer run folders for analysis: run.yaml and trials.jsonl, every problem named.

The report, the stimulus export and the machine rating read runs here; the
trial lines themselves are read by trial_record. No ROS here.
"""

import os
from dataclasses import dataclass, field
from typing import List

import yaml

from borfeo_ros.emotions import EMOTIONS
from borfeo_ros.run.trial_record import TrialFileError, is_ok, read_trials_file


class RunFolderError(ValueError):
    """A run, prototype or output folder is unusable; the message names file, line and key."""


@dataclass
class Run:
    """One run directory as read: run.yaml, its emotion, its trials, and notes on what was odd."""
    path: str
    name: str
    meta: dict
    emotion: str
    trials: List[dict]
    notes: List[str] = field(default_factory=list)


def _check_trial(t, path, emotion):
    where = "%s: line %d" % (path, t["_line"])
    if not is_ok(t):
        return
    vals = t.get("values")
    if not isinstance(vals, list) or not vals or not all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                                         for v in vals):
        raise RunFolderError("%s: key 'values': expected a list of numbers, got %r" % (where, vals))
    scores = t.get("scores")
    if scores is not None and not isinstance(scores, dict):
        raise RunFolderError("%s: key 'scores': expected an object, got %r" % (where, scores))


def load_run(run_dir):
    """Read a run folder: run.yaml (emotion, robot, scorer, ...) and trials.jsonl."""
    run_dir = os.path.normpath(run_dir)
    name = os.path.basename(run_dir)
    meta_path = os.path.join(run_dir, "run.yaml")
    meta = {}
    if os.path.exists(meta_path):
        try:
            with open(meta_path) as f:
                meta = yaml.safe_load(f) or {}
        except yaml.YAMLError as e:
            raise RunFolderError("%s: invalid YAML (%s)" % (meta_path, e)) from None
        if not isinstance(meta, dict):
            raise RunFolderError("%s: expected a mapping" % meta_path)
    if meta.get("mode") == "babble":
        raise RunFolderError("%s: a babble run (mode: babble) has no target emotion: stimuli and machine "
                             "ratings take emotion runs (rosrun borfeo report shows what it reached)" % meta_path)
    emotion = meta.get("emotion")
    if emotion is None:
        emotion = name.split("_", 1)[0]
        if emotion not in EMOTIONS:
            raise RunFolderError("%s: no run.yaml 'emotion' and the folder name does not start with one"
                                      % run_dir)
    emotion = str(emotion).strip().lower()
    if emotion not in EMOTIONS:
        raise RunFolderError("%s: key 'emotion': unknown emotion %r; expected one of %s"
                                  % (meta_path, emotion, ", ".join(EMOTIONS)))
    tpath = os.path.join(run_dir, "trials.jsonl")
    try:
        trials, problem = read_trials_file(tpath, line_numbers=True)
    except TrialFileError as e:
        raise RunFolderError(str(e)) from None
    notes = [problem] if problem else []
    for t in trials:
        _check_trial(t, tpath, emotion)
    return Run(path=run_dir, name=name, meta=meta, emotion=emotion, trials=trials, notes=notes)


def is_babble_run(run_dir):
    """Whether run.yaml says mode: babble (a run with no target emotion)."""
    try:
        with open(os.path.join(run_dir, "run.yaml")) as f:
            meta = yaml.safe_load(f) or {}
    except (OSError, yaml.YAMLError):
        return False
    return isinstance(meta, dict) and meta.get("mode") == "babble"


def discover_runs(paths, emotion_runs=False):
    """Run folders among ``paths``: each is a run folder (has trials.jsonl) or a folder of them.

    ``emotion_runs``: a folder of runs gives only its emotion runs (its babble runs are left
    out); a babble run named itself is still returned, for load_run to refuse by name."""
    found = []
    for p in paths:
        if os.path.isfile(os.path.join(p, "trials.jsonl")):
            found.append(p)
        elif os.path.isdir(p):
            subs = sorted(os.path.join(p, d) for d in os.listdir(p)
                          if os.path.isfile(os.path.join(p, d, "trials.jsonl"))
                          and not (emotion_runs and is_babble_run(os.path.join(p, d))))
            if not subs:
                raise RunFolderError("%s: neither a run folder (no trials.jsonl) nor a folder of runs" % p)
            found.extend(subs)
        else:
            raise RunFolderError("%s: no such folder" % p)
    out, seen = [], set()
    for p in found:
        r = os.path.realpath(p)
        if r not in seen:
            seen.add(r)
            out.append(p)
    return out
