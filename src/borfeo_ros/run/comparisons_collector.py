"""People's choices between two faces: one pair open at a time, the answers pooled over raters.

For objective preference and preference_blend each new trial is shown beside
one earlier trial and people answer "which looks more <emotion>?": the new
one ("trial"), the earlier one ("other") or "about the same" ("tie"). Plain
Python (no rospy): optimizer_node offers `ComparisonCollector.submit` as
borfeo/submit_comparison and latches `snapshot()` on borfeo/comparison_request.

Rules (answer_collector's, and these):
* an answer names its pair (trial and other); one for another pair is
  refused (wrong_pair), one for a pair no longer open too (late), and one
  while no pair is open (not_awaiting);
* a choice is exactly "trial", "other" or "tie" (bad_choice); a rater is an
  id (bad_rater); trial and other are trial indices (bad_request);
* one answer per rater per pair (duplicate); every answer counts, pooled
  into the preference model with its rater's name;
* the pair closes "compared" once `min_raters` raters answered; with a
  timeout and fewer, "timed out" (ComparisonsTimedOut, with the answers that
  came: the trial is failed with failure_cause "rating" and not told).

The refusal codes are SubmitComparison.srv's. Both photos are on disk
before the pair opens: the snapshot carries their paths under the run
directory.
"""

from dataclasses import dataclass
from typing import Optional

from ..emotions import emotion_index
from .answer_collector import AnswerCollector, AnswerRefused, AnswersTimedOut, Question, check_index, check_rater
from .preference import CHOICES
from .trial_log import utc_now

REFUSAL_CODES = ("not_awaiting", "wrong_pair", "late", "duplicate", "bad_choice", "bad_rater", "bad_request")


class ComparisonRefused(AnswerRefused):
    """An answer to a pair that is not counted; `code` is one of REFUSAL_CODES."""


class ComparisonsTimedOut(AnswersTimedOut):
    """Too few raters chose before the pair's timeout; `answers` are those that came."""


@dataclass
class _Pair(Question):
    other: int = -1
    emotion: str = ""
    trial_image: str = ""
    other_image: str = ""


class ComparisonCollector(AnswerCollector):
    """One pair of trials open for people's choice at a time; thread-safe (answer_collector's rules)."""

    answered = "compared"
    verb = "compared"
    noun = "comparisons"
    nothing_open = "no pair awaits comparisons now"
    one_each = "one answer per rater per pair"

    # -- the loop's side -----------------------------------------------------------------------
    def open(self, trial: int, other: int, emotion: str, trial_image: str = "", other_image: str = "",
             min_raters: int = 1, timeout: Optional[float] = None) -> None:
        """Ask which of trial and other looks more `emotion` (their photos' paths under the run
        directory); `timeout`: s to wait for `min_raters` (None: as long as it takes)."""
        emotion_index(emotion)
        if int(trial) == int(other):
            raise ValueError("trial %d cannot be compared with itself" % trial)
        self._open_question(_Pair(int(trial), int(min_raters), self._clock(),
                                  None if timeout is None else float(timeout), other=int(other), emotion=emotion,
                                  trial_image=trial_image or "", other_image=other_image or ""))

    def _timed_out(self, message, answers):
        return ComparisonsTimedOut(message, answers)

    # -- the raters' side ----------------------------------------------------------------------
    def submit(self, trial, other, rater, choice) -> dict:
        """Count one rater's choice for the open pair; raises ComparisonRefused.

        Returns the counted entry: {trial, other, rater, choice, time}, as the
        trial's log keeps it."""
        check_index(trial, "trial", ComparisonRefused)
        check_index(other, "other", ComparisonRefused)
        check_rater(rater, ComparisonRefused)
        if not isinstance(choice, str) or choice not in CHOICES:
            raise ComparisonRefused("bad_choice", "choice must be one of %s (trial: the new face, other: the "
                                    "earlier one, tie: about the same), got %r" % (", ".join(CHOICES), choice))
        with self._cond:
            current = self._open
            if current is None or (current.trial, current.other) != (trial, other):
                raise self._wrong_pair(trial, other, current)
            entry = {"trial": trial, "other": other, "rater": rater, "choice": choice, "time": utc_now()}
            snapshot = self._count(current, entry, ComparisonRefused)
        self._on_change(snapshot)
        return dict(entry)

    def _wrong_pair(self, trial, other, current):
        if current is not None and current.trial == trial:
            return ComparisonRefused("wrong_pair", "trial %d is compared with trial %d, not %d" % (
                trial, current.other, other))
        late = self._late(trial, ComparisonRefused)
        if late is not None:
            return late
        if current is None:
            return self._not_awaiting(ComparisonRefused)
        return ComparisonRefused("wrong_pair", "trial %d with %d is not open for comparisons; trial %d with %d is"
                                 % (trial, other, current.trial, current.other))

    def _question_snapshot(self, question):
        return {"other": question.other, "emotion": question.emotion, "trial_image": question.trial_image,
                "other_image": question.other_image}
