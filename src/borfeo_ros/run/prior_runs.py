"""Warm start: every earlier trial on the same face, camera and scorer, for any emotion.

A second day at the robot need not start from zero: the trials of earlier
runs (their run directories) are told to the model before the first new
trial. Each trial's log keeps all seven scores, so a trial of a sadness run
is an observation of fear's objective too: its objective is recomputed for
the new run's emotion and objective kind from its logged scores
(objective.objective_value). Only runs that can be trusted to describe the
same black box are used: the same robot file (its sha256 in run.yaml),
parameter space, antagonist encoding, scorer (backend and version) and face
lock. (mix and imitate are recomputed with the new run's weights or profile.)
Objectives that need people's ratings (human, blend) cannot be
recomputed from the scores; for them a run must also have the same emotion
and objective, and its logged objective is told (the rule before every
trial taught every emotion).

A run named explicitly that does not match is an error naming each
mismatch (key, that run's value, this run's); a typo should not silently
give a cold start. A run found by scanning a runs root (scan_runs) that does
not match is skipped with the same note. Trials whose scores are missing or
malformed are skipped and counted.

A GP's fit grows with the cube of its data, so at most a cap of the loaded
trials is told (subsample): the best half for the new run's objective, the
rest spread over the space.
"""

from __future__ import annotations

import math
import os
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np
import yaml

from .objective import RECOMPUTABLE, objective_value
from .trial_log import RUN, read_trials
from .trial_record import logged_scores

# run.yaml keys a run must share with this one (when this one's settings name them).
MATCH_KEYS = ("space", "antagonists", "face_lock")

Mismatch = Tuple[str, object, object]     # (key, that run's value, this run's)


def started_from_trials(stored) -> int:
    """How many earlier trials a run's run.yaml (`stored`) says it started from (0: a cold start),
    also when it dropped them since (a changed face)."""
    return int(((stored or {}).get("prior_trials") or {}).get("trials") or 0)


class PriorTrials:
    """What was loaded: points and values to tell, face-hiding poses, and per run a note.

    ``scores`` holds each told trial's seven scores (EMOTIONS order) and
    ``dirs`` the run directory it came from, for a model of all seven."""

    def __init__(self):
        self.xs: List[List[int]] = []
        self.ys: List[float] = []
        self.scores: List[List[float]] = []
        self.dirs: List[str] = []
        self.hidden: List[List[int]] = []
        self.runs: List[Dict] = []
        self.available: Optional[int] = None     # trials loaded before subsample (None: not subsampled)
        self.face_boxes: Dict[str, List[int]] = {}   # run dir -> the face box its trials were scored in

    def __len__(self):
        return len(self.xs)

    def record(self):
        """For run.yaml: which runs were told, how many trials each, and how many were available."""
        return {"runs": self.runs, "trials": len(self.xs),
                "available": len(self.xs) if self.available is None else self.available,
                "hidden": len(self.hidden)}

    def best_point(self) -> Optional[List[int]]:
        """The told trial of the highest value for this run (None: none told)."""
        return list(self.xs[int(np.argmax(self.ys))]) if self.xs else None

    def used_runs(self) -> int:
        """How many runs gave at least one told trial."""
        return sum(1 for r in self.runs if r.get("told", r.get("used")))

    def face_box(self) -> Optional[List[int]]:
        """The locked face box most of the told trials were scored in (None: none was locked)."""
        counts: Dict[Tuple[int, ...], int] = {}
        for d in self.dirs:
            box = self.face_boxes.get(d)
            if box:
                counts[tuple(box)] = counts.get(tuple(box), 0) + 1
        return list(max(counts, key=counts.get)) if counts else None

    def skipped_runs(self) -> List[Dict]:
        """The notes of the runs left out, each with why ('skipped')."""
        return [r for r in self.runs if r.get("skipped")]

    def take(self, keep: Sequence[int]) -> "PriorTrials":
        """A copy with the trials at indexes `keep` (in that order), the runs' notes counting
        what each run had told ('told')."""
        out = PriorTrials()
        for name in ("xs", "ys", "scores", "dirs"):
            setattr(out, name, [getattr(self, name)[i] for i in keep])
        out.hidden = list(self.hidden)
        out.face_boxes = dict(self.face_boxes)
        out.available = len(self) if self.available is None else self.available
        told = {}
        for d in out.dirs:
            told[d] = told.get(d, 0) + 1
        out.runs = [dict(r, told=told.get(r["dir"], 0)) if r.get("used") else dict(r) for r in self.runs]
        return out


def _read_config(run_dir):
    path = os.path.join(run_dir, RUN)
    if not os.path.isfile(path):
        return None
    try:
        with open(path) as f:
            data = yaml.safe_load(f)
    except (OSError, yaml.YAMLError):
        return {}
    return data if isinstance(data, dict) else {}


def _scorer_of(config):
    s = config.get("scorer")
    if not isinstance(s, dict):
        return None
    return {"backend": s.get("backend"), "version": None if s.get("version") is None else str(s.get("version"))}


def _short(v):
    return v[:12] if isinstance(v, str) and len(v) == 64 else v


def mismatches(config, emotion, robot_sha256, settings) -> List[Mismatch]:
    """Every way a run's run.yaml does not describe this run's black box: [(key, theirs, ours)].

    ``settings`` may name space, antagonists, face_lock (compared with the
    run's), scorer ({backend, version}: compared when given and not None),
    objective and human_objective (a rated objective also needs the same
    emotion and objective)."""
    out = []
    sha = (config.get("robot") or {}).get("sha256") if isinstance(config.get("robot"), dict) else None
    if not sha or sha != robot_sha256:
        out.append(("robot.sha256", _short(sha) or "missing", _short(robot_sha256)))
    for key in MATCH_KEYS:
        if key in settings:
            theirs = config.get(key, settings[key])      # a run.yaml older than the key: not compared
            if theirs != settings[key]:
                out.append((key, theirs, settings[key]))
    ours = settings.get("scorer")
    if ours is not None:
        ours = {"backend": ours.get("backend"), "version": None if ours.get("version") is None
                else str(ours.get("version"))}
        theirs = _scorer_of(config) or {"backend": "missing", "version": "missing"}
        for part in ("backend", "version"):
            if theirs[part] != ours[part]:
                out.append(("scorer." + part, theirs[part], ours[part]))
    kind = settings.get("objective", "target")
    if kind not in RECOMPUTABLE:
        # Ratings are not in the scores: only a run rated for the same emotion the same way.
        for key, ours_v in (("emotion", emotion), ("objective", kind),
                            ("human_objective", settings.get("human_objective", "target"))):
            theirs_v = config.get(key, "target" if key == "human_objective" else None)
            if theirs_v != ours_v:
                out.append((key, theirs_v, ours_v))
    return out


def describe(found: Sequence[Mismatch]) -> str:
    """'key: that run has X, this one Y; ...' for a list of mismatches."""
    return "; ".join("%s: that run has %r, this one %r" % m for m in found)


def mismatch(config, emotion, robot_sha256, settings):
    """Why a run's run.yaml does not describe the same black box (None: it does)."""
    found = mismatches(config, emotion, robot_sha256, settings)
    return describe(found) if found else None


def scan_runs(runs_root, exclude=()):
    """The run directories (those with a run.yaml) one level under runs_root, by name; none of `exclude`."""
    if not os.path.isdir(runs_root):
        return []
    skip = {os.path.realpath(p) for p in exclude if p}
    return [d for d in (os.path.join(runs_root, name) for name in sorted(os.listdir(runs_root)))
            if os.path.realpath(d) not in skip and os.path.isfile(os.path.join(d, RUN))]


def find_prior_runs(runs_root, emotion, robot_sha256, settings=None, exclude=()):
    """Run directories under runs_root (one level) that match, of any emotion; oldest name first."""
    return [d for d in scan_runs(runs_root, exclude)
            if mismatch(_read_config(d) or {}, emotion, robot_sha256, settings or {}) is None]


def subsample(prior: PriorTrials, cap: int, space, seed: int = 0) -> PriorTrials:
    """At most `cap` of prior's trials (0, or no more than cap: all of them, as they are),
    chosen by subsample_indexes."""
    n = len(prior)
    if cap <= 0 or n <= cap:
        prior.available = n
        return prior
    return prior.take(subsample_indexes(prior.xs, prior.ys, cap, space.bounds, seed))


def subsample_indexes(xs, ys, cap: int, bounds, seed: int = 0) -> List[int]:
    """The indexes of at most `cap` of the trials (xs, ys): all of them when no more.

    The best cap // 2 by their objective are kept (the region a run will
    search), then the rest are chosen one at a time as the trial farthest from
    every one kept so far (greedy maximin over the normalized box `bounds`), so
    a model still sees all of the face. Deterministic: the same trials, cap and
    seed give the same subset (the seed picks the first point only when no best
    one is kept, cap 1)."""
    n = len(xs)
    if cap <= 0 or n <= cap:
        return list(range(n))
    order = np.argsort(-np.asarray(ys, dtype=float), kind="stable")       # best first; ties: the earlier trial
    keep = [int(i) for i in order[:cap // 2]]
    lo, hi = np.array(bounds, dtype=float).T
    x = (np.asarray(xs, dtype=float) - lo) / np.where(hi > lo, hi - lo, 1.0)
    if not keep:
        keep = [int(np.random.default_rng(seed).integers(n))]
    # Each trial's distance to the nearest kept one, updated as trials are kept.
    nearest = np.min([np.linalg.norm(x - x[i], axis=1) for i in keep], axis=0)
    nearest[keep] = -1.0
    while len(keep) < cap:
        i = int(np.argmax(nearest))
        keep.append(i)
        nearest = np.minimum(nearest, np.linalg.norm(x - x[i], axis=1))
        nearest[keep] = -1.0
    return keep


def load_prior_trials(run_dirs, emotion, robot_sha256, space, settings=None, strict=True, model=None):
    """The usable trials of `run_dirs` for a model over `space`, valued for `emotion`.

    ``settings``: the new run's space, antagonists, face_lock, scorer and
    objective (see mismatches), and for objective mix or imitate its
    ``vector`` (the weights, the profile). ``strict``: a listed run that is missing or
    does not match raises ValueError (else it is skipped with a note). Trials
    with status ok are told with their objective recomputed from their
    logged scores for `emotion` and the objective kind (`model`: the human
    model of objective human_model); a trial without usable scores is
    skipped and counted (no_scores). Face-hiding poses (failure_cause pose)
    are returned in ``hidden``; other failures and confirm-phase re-films of
    the same pose are kept as they are (every re-film is a real
    observation)."""
    if not robot_sha256:
        raise ValueError("the robot file's sha256 is needed to match earlier runs")
    settings = settings or {}
    kind = settings.get("objective", "target")
    recompute = kind in RECOMPUTABLE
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
        used = bad = no_scores = 0
        for t in trials:
            p = t.get("params")
            if not isinstance(p, list) or len(p) != space.n_dims or not all(
                    isinstance(v, (int, float)) and lo <= int(v) <= hi for v, (lo, hi) in zip(p, space.bounds)):
                bad += 1
                continue
            x = [int(v) for v in p]
            if t.get("status") == "ok":
                scores = logged_scores(t)
                if recompute:
                    if scores is None:
                        no_scores += 1
                        continue
                    y = objective_value(scores, emotion, kind, model, settings.get("vector"))
                else:
                    y = t.get("objective")
                    if isinstance(y, bool) or not isinstance(y, (int, float)) or not math.isfinite(float(y)):
                        no_scores += 1
                        continue
                out.xs.append(x)
                out.ys.append(float(y))
                out.scores.append(scores)
                out.dirs.append(d)
                used += 1
            elif t.get("failure_cause") == "pose":
                out.hidden.append(x)
        note = {"dir": d, "used": used}
        box = cfg.get("face_box_locked")
        if isinstance(box, list) and len(box) == 4 and all(isinstance(v, int) for v in box):
            out.face_boxes[d] = box
        if cfg.get("mode") == "babble":
            note["mode"] = "babble"           # a babble run (no emotion): every trial is for any emotion
        elif cfg.get("emotion") and cfg.get("emotion") != emotion:
            note["emotion"] = cfg.get("emotion")
        if bad:
            note["outside_space"] = bad
        if no_scores:
            note["no_scores"] = no_scores
        if problem:
            note["problem"] = problem
        out.runs.append(note)
    return out


def split_dirs(text: Optional[str]):
    """'~prior' as given: 'DIR,DIR' or a list -> the directories."""
    if not text:
        return []
    items = text if isinstance(text, (list, tuple)) else str(text).split(",")
    return [os.path.expanduser(str(s).strip()) for s in items if str(s).strip()]
