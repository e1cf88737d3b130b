"""Warm start: the trials of earlier runs of the same emotion on the same robot.

A second day at the robot need not start from zero: the trials of earlier
runs (their run directories) are told to the model before the first new
trial. Only runs that can be trusted to describe the same black box are used:
the same emotion, robot file (its sha256 in run.yaml), parameter space,
antagonist encoding and objective. A run named explicitly that does not
match is an error (a typo should not silently give a cold start); a run
found by scanning a runs root that does not match is skipped.
"""

from __future__ import annotations

import os
from typing import Dict, List, Optional

import yaml

from .trial_log import RUN, read_trials

MATCH_KEYS = ("space", "antagonists", "objective")


class PriorTrials:
    """What was loaded: points and values to tell, face-hiding poses, and per run a note."""

    def __init__(self):
        self.xs: List[List[int]] = []
        self.ys: List[float] = []
        self.hidden: List[List[int]] = []
        self.runs: List[Dict] = []

    def __len__(self):
        return len(self.xs)

    def record(self):
        """For run.yaml: which runs were told, how many trials each."""
        return {"runs": self.runs, "trials": len(self.xs), "hidden": len(self.hidden)}


def _read_config(run_dir):
    path = os.path.join(run_dir, RUN)
    if not os.path.isfile(path):
        return None
    with open(path) as f:
        return yaml.safe_load(f) or {}


def mismatch(config, emotion, robot_sha256, settings):
    """Why a run's run.yaml does not describe the same black box (None: it does)."""
    if config.get("emotion") != emotion:
        return "emotion %r, not %r" % (config.get("emotion"), emotion)
    sha = (config.get("robot") or {}).get("sha256")
    if not sha or sha != robot_sha256:
        return "robot file hash %s, not %s" % ((sha or "missing")[:12], robot_sha256[:12])
    for key in MATCH_KEYS:
        if key in settings and config.get(key, settings[key]) != settings[key]:
            return "%s %r, not %r" % (key, config.get(key), settings[key])
    return None


def find_prior_runs(runs_root, emotion, robot_sha256, settings=None, exclude=()):
    """Run directories under runs_root (one level) that match; oldest first."""
    if not os.path.isdir(runs_root):
        return []
    skip = {os.path.realpath(p) for p in exclude if p}
    out = []
    for name in sorted(os.listdir(runs_root)):
        d = os.path.join(runs_root, name)
        if os.path.realpath(d) in skip or not os.path.isdir(d):
            continue
        cfg = _read_config(d)
        if cfg is not None and mismatch(cfg, emotion, robot_sha256, settings or {}) is None:
            out.append(d)
    return out


def load_prior_trials(run_dirs, emotion, robot_sha256, space, settings=None, strict=True):
    """The usable trials of `run_dirs` for a model over `space`.

    ``settings``: the new run's space, antagonists and objective (compared
    with each run's). ``strict``: a listed run that is missing or does not
    match raises ValueError (else it is skipped with a note). Trials with
    status ok are told with their objective; face-hiding poses
    (failure_cause pose) are returned in ``hidden``; other failures and
    confirm-phase re-films of the same pose are kept as they are (every
    re-film is a real observation)."""
    if not robot_sha256:
        raise ValueError("the robot file's sha256 is needed to match earlier runs")
    settings = settings or {}
    out = PriorTrials()
    for d in run_dirs:
        cfg = _read_config(d)
        why = "not a run directory (no %s)" % RUN if cfg is None else mismatch(cfg, emotion, robot_sha256, settings)
        if why:
            if strict:
                raise ValueError("prior run %s: %s" % (d, why))
            out.runs.append({"dir": d, "used": 0, "skipped": why})
            continue
        trials, problem = read_trials(d)
        used = bad = 0
        for t in trials:
            p = t.get("params")
            if not isinstance(p, list) or len(p) != space.n_dims or not all(
                    lo <= int(v) <= hi for v, (lo, hi) in zip(p, space.bounds)):
                bad += 1
                continue
            if t.get("status") == "ok" and t.get("objective") is not None:
                out.xs.append([int(v) for v in p])
                out.ys.append(float(t["objective"]))
                used += 1
            elif t.get("failure_cause") == "pose":
                out.hidden.append([int(v) for v in p])
        note = {"dir": d, "used": used}
        if bad:
            note["outside_space"] = bad
        if problem:
            note["problem"] = problem
        out.runs.append(note)
    return out


def split_dirs(text: Optional[str]):
    """'~prior_runs' as given: 'DIR,DIR' or a list -> the directories."""
    if not text:
        return []
    items = text if isinstance(text, (list, tuple)) else str(text).split(",")
    return [os.path.expanduser(str(s).strip()) for s in items if str(s).strip()]
