"""Human ratings as the objective: collecting them per trial, and a scorer that waits for them.

The paper's limit is machine-perceived emotion; this module lets people rate
the robot's face while it holds a trial's pose. It is plain Python (no rospy):
the optimizer node offers `RatingCollector.submit` as a ROS service and
publishes `RatingCollector.snapshot()`; the web console and a lab's own tools
(PsychoPy, a script) call that service.

Rules, one place for all of them:
* one trial at a time is open for ratings; a rating names its trial, so a
  late rating (for a finished trial) or one for a trial not yet shown is
  refused with a message, never counted for the wrong face;
* one rating per rater per trial; values are integers 1..7 (1 = not at all,
  7 = very much, as in the paper's study); only the emotions the trial asks
  for are accepted;
* a trial closes when `min_raters` raters have rated it; with a timeout and
  too few raters it closes as failed: the loop writes a failed trial
  (failure_cause "rating") with its image, the machine's scores and the
  ratings that came, and the model is told nothing (never a made-up score);
* a rating r maps to (r - 1) / 6 in 0..1, the scale of the machine scores, so
  the loop's objectives (target, normalized, margin) apply unchanged.

`RatedScorer` is the loop's `score(not_before)` for `objective: human` and
`blend`: it scores the frame with the machine scorer (for the image, and for
the machine-vs-human comparison), waits for the ratings and returns a
`RatedScore` whose seven scores are what the objective is computed from:
the mapped mean ratings (human), or per emotion
(1 - w) * machine + w * mapped mean rating (blend; an emotion not asked about
keeps its machine score).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Callable, List, Optional, Sequence

import numpy as np

from ..emotions import EMOTIONS, emotion_index
from .answer_collector import (
    RATER_PATTERN,
    AnswerCollector,
    AnswerRefused,
    AnswersTimedOut,
    Question,
    check_index,
    check_rater,
    check_wait,
)
from .objective import OBJECTIVES, RATED_OBJECTIVES
from .ports import Score
from .trial_log import utc_now

RATING_MIN = 1
RATING_MAX = 7
MODES = RATED_OBJECTIVES
__all__ = ["RATER_PATTERN", "RatedScore", "RatedScorer", "RatingCollector", "RatingRefused", "RatingsTimedOut",
           "check_trial", "check_value", "rating_to_unit", "score_fields", "summarize"]


def rating_to_unit(rating: float) -> float:
    """A 1..7 rating on the machine scores' 0..1 scale: (r - 1) / 6."""
    return (float(rating) - RATING_MIN) / (RATING_MAX - RATING_MIN)


class RatingRefused(AnswerRefused):
    """A rating that is not counted; `code` names the rule for programs."""


def check_trial(trial) -> int:
    """A trial index as a rating names it; RatingRefused otherwise."""
    return check_index(trial, "trial", RatingRefused)


def check_value(emotion: str, value) -> int:
    """A rating value as an int 1..7; RatingRefused otherwise (3.5, "5", true are refused)."""
    if (isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value)
            or value != int(value) or not RATING_MIN <= value <= RATING_MAX):
        raise RatingRefused("out_of_range", "%s: %r is not a whole number %d..%d "
                            "(1 = not at all, 7 = very much)" % (emotion, value, RATING_MIN, RATING_MAX))
    return int(value)


class RatingsTimedOut(AnswersTimedOut):
    """Too few raters before the timeout; `ratings` are those that came (kept in the trial)."""

    @property
    def ratings(self) -> List[dict]:
        """The ratings that came before the timeout."""
        return self.answers


@dataclass
class _RatedTrial(Question):
    emotion: str = ""
    emotions: List[str] = field(default_factory=list)


class RatingCollector(AnswerCollector):
    """Thread-safe: `submit` comes from service threads, `wait_for` from the loop (answer_collector's rules)."""

    answered = "rated"
    verb = "rated"
    noun = "ratings"
    nothing_open = "no trial awaits ratings now"
    one_each = "one rating per rater per trial"

    # -- the loop's side -----------------------------------------------------------------------
    def open(self, trial: int, emotion: str, emotions: Sequence[str], min_raters: int = 1,
             timeout: Optional[float] = None) -> None:
        """Start collecting for `trial` (the face now holds its pose); `timeout`: s to wait
        for `min_raters` (None: as long as it takes), shown as a countdown by the pages."""
        emotion_index(emotion)
        emotions = list(emotions)
        for e in emotions:
            emotion_index(e)
        if emotion not in emotions:
            raise ValueError("the rated emotions %s must include the target %r" % (emotions, emotion))
        self._open_question(_RatedTrial(int(trial), int(min_raters), self._clock(),
                                        None if timeout is None else float(timeout), emotion=emotion,
                                        emotions=emotions))

    def _timed_out(self, message, answers):
        return RatingsTimedOut(message, answers)

    # -- the raters' side ----------------------------------------------------------------------
    def submit(self, trial, rater, ratings) -> dict:
        """Count one rater's ratings for one trial; raises RatingRefused."""
        check_trial(trial)
        check_rater(rater, RatingRefused)
        if not isinstance(ratings, dict) or not ratings:
            raise RatingRefused("bad_request", "ratings must be an object of emotion -> 1..7, "
                                "e.g. {\"sadness\": 5}")
        with self._cond:
            current = self._open
            if current is None or current.trial != trial:
                raise self._wrong_trial(trial, current)
            clean = {}
            for emotion, value in ratings.items():
                if emotion not in EMOTIONS:
                    raise RatingRefused("unknown_emotion", "unknown emotion %r; expected one of %s" % (
                        emotion, ", ".join(EMOTIONS)))
                if emotion not in current.emotions:
                    raise RatingRefused("emotion_not_asked", "trial %d asks about %s, not %r" % (
                        trial, ", ".join(current.emotions), emotion))
                clean[emotion] = check_value(emotion, value)
            missing = [e for e in current.emotions if e not in clean]
            if missing:
                raise RatingRefused("missing_emotion", "trial %d asks about every one of %s; "
                                    "missing: %s" % (trial, ", ".join(current.emotions), ", ".join(missing)))
            entry = {"rater": rater, "ratings": clean, "time": utc_now()}
            snapshot = self._count(current, entry, RatingRefused)
        self._on_change(snapshot)
        return dict(entry)

    def _wrong_trial(self, trial, current):
        late = self._late(trial, RatingRefused)
        if late is not None:
            return late
        if current is None:
            return self._not_awaiting(RatingRefused)
        return RatingRefused("wrong_trial", "trial %d is not open for ratings; trial %d is" % (
            trial, current.trial))

    def _question_snapshot(self, question):
        return {"emotion": question.emotion, "emotions": list(question.emotions)}


def summarize(ratings: Sequence[dict], emotions: Sequence[str]) -> dict:
    """Mean, standard deviation (n - 1; 0 for one rater) and count per emotion."""
    out = {}
    for e in emotions:
        values = np.array([r["ratings"][e] for r in ratings if e in r["ratings"]], dtype=float)
        if values.size:
            out[e] = {"mean": float(values.mean()), "sd": float(values.std(ddof=1)) if values.size > 1 else 0.0,
                      "n": int(values.size)}
    return out


@dataclass
class RatedScore(Score):
    """A Score whose seven values come (partly) from people; `record` goes into the trial."""

    record: dict = field(default_factory=dict)


class RatedScorer:
    """The loop's `score(not_before)` for objective human or blend.

    `machine_score(not_before)` is the machine scorer (a Score or
    ScorerUnavailable); `trial_index()` the index of the trial being scored
    (the loop's len(state.trials)). A trial whose ratings timed out is
    returned as scored without an objective (failure_cause "rating"): the
    loop keeps its frame, the machine's scores and the ratings that came."""

    def __init__(self, collector: RatingCollector, machine_score: Callable[[float], Score], emotion: str,
                 mode: str = "human", human_weight: float = 0.5, min_raters: int = 1,
                 timeout: Optional[float] = None, rate_all_emotions: bool = False,
                 objective: str = "target", trial_index: Callable[[], int] = lambda: 0,
                 should_stop: Callable[[], bool] = lambda: False):
        if mode not in MODES:
            raise ValueError("mode must be one of %s, got %r" % (", ".join(MODES), mode))
        emotion_index(emotion)
        if not 0.0 <= float(human_weight) <= 1.0:
            raise ValueError("human_weight must be in 0..1, got %r" % (human_weight,))
        self.min_raters, self.timeout = check_wait(min_raters, timeout)
        if objective not in OBJECTIVES:
            raise ValueError("human_objective must be one of %s, got %r" % (", ".join(OBJECTIVES), objective))
        if objective != "target" and not rate_all_emotions:
            raise ValueError("human_objective %s compares the target with the other emotions: it needs "
                             "rate_all_emotions" % objective)
        self.collector = collector
        self.machine_score = machine_score
        self.emotion = emotion
        self.mode = mode
        self.human_weight = float(human_weight)
        self.emotions = list(EMOTIONS) if rate_all_emotions else [emotion]
        self.trial_index = trial_index
        self.should_stop = should_stop

    def __call__(self, not_before: float) -> RatedScore:
        """The trial's RatedScore: the machine's scores and, once people rated the face, its objective."""
        index = self.trial_index()
        machine = self.machine_score(not_before)
        if self.mode == "blend" and not machine.face_found:
            return RatedScore(**score_fields(machine))  # the loop looks again, as without people
        self.collector.open(index, self.emotion, self.emotions, self.min_raters, self.timeout)
        fields = score_fields(machine)
        # People were shown the face: a rating failure is not a lost face.
        fields["face_found"] = True
        try:
            ratings = self.collector.wait_for(index, self.should_stop)
        except RatingsTimedOut as e:
            fields.update(failure_cause="rating", message="too few ratings: %s" % e)
            return RatedScore(record=self._record(e.ratings, summarize(e.ratings, self.emotions), machine, None),
                              **fields)
        summary = summarize(ratings, self.emotions)
        human = np.array([rating_to_unit(summary[e]["mean"]) if e in summary else np.nan for e in EMOTIONS])
        machine_scores = np.asarray(machine.scores, dtype=float)
        if self.mode == "human":
            scores = np.where(np.isnan(human), 0.0, human)
        else:
            w = self.human_weight
            scores = np.where(np.isnan(human), machine_scores, (1 - w) * machine_scores + w * human)
        fields["scores"] = scores
        return RatedScore(record=self._record(ratings, summary, machine, human), **fields)

    def _record(self, ratings, summary, machine, human):
        """The trial's people and machine parts; `human`: the mapped mean ratings, None when the
        trial got too few to count (its summary still says what came)."""
        part = {"emotions": list(self.emotions), "summary": summary,
                "weight": 1.0 if self.mode == "human" else self.human_weight}
        if human is not None:
            part["scores"] = {e: float(h) for e, h in zip(EMOTIONS, human) if not np.isnan(h)}
        else:
            part["min_raters"] = self.min_raters
        return {"ratings": list(ratings), "human": part,
                "machine": {"scores": {e: float(s) for e, s in zip(EMOTIONS, np.asarray(machine.scores, float))},
                            "face_found": bool(machine.face_found), "backend": machine.backend}}


def score_fields(score: Score) -> dict:
    """A Score's fields, to build a scorer's own Score from the machine's: all of them
    (the camera's change_from_neutral too, so the loop's camera check holds when people
    score) but the failure cause, which the people's answers decide."""
    return {f.name: getattr(score, f.name) for f in dataclasses.fields(Score) if f.name != "failure_cause"}
