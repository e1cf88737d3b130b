"""The trial record: one line of a run's trials.jsonl, and everything that reads it.

A trial record is a JSON object; :func:`new_trial` is the one place that
builds it (the run loop calls it), and :data:`FIELDS` says what each key
means. The run loop, the run's end (run_results), the report, the stimulus
export and the console all read records through this module, so a new field
is added here once.

Plain Python and numpy: no pandas, no matplotlib, no ROS (the optimizer
imports this at run time).
"""

import json
import math
import os
from typing import List, Mapping, Optional, Sequence, Tuple

import numpy as np

from ..emotions import EMOTIONS

# The top set of a run's end (best.yaml) and of the report: the paper's human
# study used the five best expressions that are not near-copies of one another.
DEFAULT_TOP_K = 5
# Euclidean distance between two 35-value actuator vectors (0..255 each).
# 60 is e.g. one actuator 60 units apart, or all 35 about 10 apart; two
# uniformly random vectors are ~600 apart.
DEFAULT_MIN_DISTANCE = 60.0

STATUS_OK = "ok"
STATUS_FAILED = "failed"
# failure_cause of a failed trial: the robot did not do what it was told;
# the pose hid the face (found again at neutral); no face even at neutral
# (or the scorer gone); too few people rated the face before rating_timeout.
FAILURE_CAUSES = ("robot", "pose", "setup", "rating")

FIELDS = {
    "index": "0-based trial number within the run",
    "phase": "seed (a named pose tried first), initial (space-filling), model (chosen by the GP) or confirm "
             "(one of the best candidates filmed again at the end of the run, confirm.py)",
    "seed": "a seed trial's label (prototype, earlier_best, prior_best; a babble run's prototype_<emotion>); "
            "absent otherwise",
    "emotion": "the run's target emotion",
    "params": "the point in the search space (integers, one per search dimension)",
    "values": "the commanded pose: one actuator value (0..255) per axis",
    "measured": "the pose the controller reported at arrival, or null (open loop, or no arrival)",
    "arrival": "{feedback, seconds, max_error} of the move, or null when the robot never arrived",
    "scores": "the scorer's seven emotion scores (zeros when nothing was scored)",
    "objective": "the value told to the optimizer, or null for a failed trial",
    "face_found": "whether the scored frames showed a face (true for a rating failure: the machine saw it)",
    "status": "ok or failed",
    "failure": "what went wrong (null when ok)",
    "failure_cause": "robot, pose, setup or rating (null when ok); rating keeps the image, the machine's "
                     "scores and the ratings that came",
    "image": "the scored frame, relative to the run directory, or null",
    "backend": "the scorer backend that scored the trial",
    "stamp": "UTC time the record was written (ISO 8601)",
    "timings": "seconds spent per step (ask, move, score, log, trial, ...)",
    # objective preference / preference_blend (compared_scorer, preference_optimizer):
    "partner": "the earlier trial this one was shown beside, or null (the run's first trial)",
    "comparisons": "people's answers about the pair: [{trial, other, rater, choice (trial | other | tie), time}]",
    "preference": "the model when the trial was told: {utility (posterior mean), n_comparisons, n_trials"
                  "[, machine, weight (preference_blend)]}",
}


class TrialFileError(ValueError):
    """A trials.jsonl cannot be read; the message names the file and line."""


# --------------------------------------------------------------------------
# Building a record
# --------------------------------------------------------------------------

def new_trial(index, phase, emotion, params, values, scores, objective, *, measured=None, arrival=None,
              failure=None, failure_cause=None, face_found=None, backend="", stamp="", timings=None, seed=None,
              extra=None):
    """One trial record (see :data:`FIELDS`). A trial is ok when it has an objective.

    ``face_found`` defaults to whether it is ok; a failed trial whose frame
    showed a face (a rating failure) says so.

    ``scores`` is a sequence of seven numbers in :data:`EMOTIONS` order;
    ``arrival`` an object with ``measured``, ``seconds`` and ``max_error``
    (run_loop.Arrival) or None; ``extra`` more keys (a rated trial's ratings).
    """
    ok = objective is not None
    if not ok and failure_cause is not None and failure_cause not in FAILURE_CAUSES:
        raise ValueError("failure_cause must be one of %s, got %r" % (", ".join(FAILURE_CAUSES), failure_cause))
    scores = list(scores)
    if len(scores) != len(EMOTIONS):
        raise ValueError("a trial has %d scores (%s), got %d" % (len(EMOTIONS), ", ".join(EMOTIONS), len(scores)))
    record = {
        "index": index, "phase": phase, "emotion": emotion,
        "params": [int(p) for p in params], "values": [int(v) for v in values],
        "measured": measured,
        "arrival": None if arrival is None else {
            "feedback": arrival.measured is not None, "seconds": round(arrival.seconds, 3),
            "max_error": arrival.max_error},
        "scores": {e: float(s) for e, s in zip(EMOTIONS, scores)},
        "objective": objective, "face_found": ok if face_found is None else bool(face_found),
        "status": STATUS_OK if ok else STATUS_FAILED, "failure": None if ok else failure,
        "failure_cause": None if ok else failure_cause,
        "image": None, "backend": backend,
        "stamp": stamp, "timings": timings if timings is not None else {},
    }
    if seed:
        record["seed"] = seed
    record.update(extra or {})
    return record


# --------------------------------------------------------------------------
# What a record says
# --------------------------------------------------------------------------

def finite_number(v):
    """True for a real, finite number (not None, not a bool, not NaN)."""
    try:
        return v is not None and not isinstance(v, bool) and math.isfinite(float(v))
    except (TypeError, ValueError):
        return False


def is_ok(t: Mapping) -> bool:
    """A trial whose objective counts: status ok, a face, a finite objective.

    A record without ``status`` or ``face_found`` (a hand-written or older
    file) counts when its objective is finite.
    """
    return (t.get("status", STATUS_OK) == STATUS_OK and t.get("face_found", True) is not False
            and finite_number(t.get("objective")))


def prototype_trial(trials: Sequence[Mapping]):
    """The seed trial of the emotion's prototype pose, whatever its outcome, else None.

    The run loop labels it ``seed: prototype``; ``prototype_<emotion>`` (the
    library's name for it) is accepted too. Ask :func:`is_ok` before using its
    objective.
    """
    for t in trials:
        label = str(t.get("seed") or "")
        if t.get("phase") == "seed" and (label == "prototype" or label.startswith("prototype_")):
            return t
    return None


def select_dissimilar(trials: Sequence[Mapping], k: int, min_distance: float = DEFAULT_MIN_DISTANCE):
    """The best ``k`` trials whose actuator vectors are pairwise >= ``min_distance`` apart.

    Greedy: the usable trials (:func:`is_ok`, values present) are sorted by
    objective descending (ties keep their input order); a trial is accepted
    when its ``values`` vector is at least ``min_distance`` (Euclidean,
    actuator units) from every trial accepted so far.  Stops at ``k``.
    Returns the accepted trials (the given objects), best first; fewer than
    ``k`` if not enough trials are far enough apart.
    """
    if k < 0:
        raise ValueError("k must be >= 0, got %r" % (k,))
    if not min_distance >= 0:
        raise ValueError("min_distance must be >= 0, got %r" % (min_distance,))
    usable = [t for t in trials if is_ok(t) and t.get("values") is not None]
    usable.sort(key=lambda t: -float(t["objective"]))
    accepted, vectors = [], []
    for t in usable:
        if len(accepted) >= k:
            break
        v = np.asarray(t["values"], dtype=float).ravel()
        if vectors and v.shape != vectors[0].shape:
            raise ValueError("trial %r has %d values, earlier ones %d" % (t.get("index"), v.size, vectors[0].size))
        if all(np.linalg.norm(v - w) >= min_distance for w in vectors):
            accepted.append(t)
            vectors.append(v)
    return accepted


# --------------------------------------------------------------------------
# Reading and writing trials.jsonl
# --------------------------------------------------------------------------

def read_trials_file(path, line_numbers=False) -> Tuple[List[dict], Optional[str]]:
    """(trials, problem) of a trials.jsonl: every complete record, in file order.

    A crash can leave a half-written last line: it is dropped and ``problem``
    says so (None otherwise). Any other unreadable line, a line that is not a
    JSON object, or a record without ``index`` is a :class:`TrialFileError`
    naming the file and line; so is a missing file. ``line_numbers`` adds each
    record's line number as ``_line``.
    """
    try:
        with open(path, "rb") as f:
            raw = f.read()
    except FileNotFoundError:
        raise TrialFileError("%s: no such file" % path) from None
    lines = raw.split(b"\n")
    last = max((i for i, line in enumerate(lines) if line.strip()), default=-1)
    trials, problem = [], None
    for i, line in enumerate(lines):
        if not line.strip():
            continue
        try:
            record = json.loads(line.decode("utf-8"))
        except (ValueError, UnicodeDecodeError) as e:
            why = getattr(e, "msg", None) or str(e)
            if i == last:
                problem = "%s: line %d is half-written (%s); dropped" % (path, i + 1, why)
                break
            raise TrialFileError("%s: line %d: invalid JSON (%s)" % (path, i + 1, why)) from None
        if not isinstance(record, dict):
            raise TrialFileError("%s: line %d: expected a JSON object, got %s" % (path, i + 1, type(record).__name__))
        if "index" not in record:
            raise TrialFileError("%s: line %d: key 'index' missing" % (path, i + 1))
        if line_numbers:
            record["_line"] = i + 1
        trials.append(record)
    return trials, problem


def trial_line(record) -> str:
    """A record as one trials.jsonl line (sorted keys; NaN is refused, JSON has none)."""
    return json.dumps(record, sort_keys=True, allow_nan=False) + "\n"


def append_trial(path, record):
    """Write one trial line and make it durable (fsync) before returning."""
    line = trial_line(record)
    with open(path, "a") as f:
        f.write(line)
        f.flush()
        os.fsync(f.fileno())


def write_trials(path, trials):
    """Replace a trials.jsonl with ``trials`` atomically (e.g. without a torn last line)."""
    tmp = path + ".repair"
    with open(tmp, "w") as f:
        for t in trials:
            f.write(json.dumps(t, sort_keys=True) + "\n")
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def logged_scores(trial) -> Optional[List[float]]:
    """A trial's seven scores in EMOTIONS order, or None when missing or malformed."""
    s = trial.get("scores")
    if isinstance(s, dict):
        s = [s.get(e) for e in EMOTIONS]
    if not isinstance(s, (list, tuple)) or len(s) != len(EMOTIONS):
        return None
    out = []
    for v in s:
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(float(v)):
            return None
        out.append(float(v))
    return out
