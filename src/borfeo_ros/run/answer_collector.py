"""What people's answers to one open question at a time share: ratings of a trial, a choice between two.

The optimizer node asks people about one thing at a time (a trial to rate,
RatingCollector; a pair of trials to choose between, ComparisonCollector).
Both keep the same bookkeeping, here once:

* at most one question is open; opening another while one is open is a
  programming error (RuntimeError), and a closed question stays closed;
* a rater is an id of 1..40 letters, digits or ``_.@-`` (starting with a
  letter or digit), and answers a question once;
* the loop waits until ``min_raters`` raters answered; with a timeout and
  too few answers the question closes as "timed out" (AnswersTimedOut, with
  the answers that came), with ``should_stop()`` or ``cancel()`` as
  "cancelled" (RunCancelled); an answer after that is refused as late;
* every change calls ``on_change(snapshot)`` outside the lock (the node
  publishes it).

Plain Python, no rospy. A subclass says what a question holds (its
``_Question`` fields), what an answer is (``submit``), and what the pages
show (``_question_snapshot``).
"""

import re
import threading
import time
from dataclasses import dataclass, field
from typing import Callable, Dict, List, Optional, Sequence

from .ports import RunCancelled

RATER_PATTERN = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.@-]{0,39}$")


class AnswerRefused(ValueError):
    """An answer that is not counted; `code` names the rule for programs, `message` says it for people."""

    def __init__(self, code: str, message: str):
        super().__init__(message)
        self.code = code
        self.message = message


class AnswersTimedOut(Exception):
    """Too few raters before the timeout; `answers` are those that came (kept in the trial)."""

    def __init__(self, message: str, answers: Sequence[dict] = ()):
        super().__init__(message)
        self.answers = list(answers)


def check_index(value, what: str, refusal=AnswerRefused) -> int:
    """A trial index as an answer names it (an int >= 0, not a bool); `refusal` ("bad_request") otherwise."""
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise refusal("bad_request", "%s must be a trial index (0, 1, ...), got %r" % (what, value))
    return value


def check_rater(rater, refusal=AnswerRefused) -> str:
    """A rater id (RATER_PATTERN); `refusal` ("bad_rater") otherwise."""
    if not isinstance(rater, str) or not RATER_PATTERN.match(rater):
        raise refusal("bad_rater", "rater must be an id of 1..40 letters, digits or _.@- "
                      "(starting with a letter or digit), got %r" % (rater,))
    return rater


def check_wait(min_raters, timeout):
    """(min_raters, timeout) of a scorer that waits for people: at least 1 rater, a positive timeout
    or None (wait as long as it takes); ValueError naming the setting otherwise."""
    if int(min_raters) < 1:
        raise ValueError("min_raters must be at least 1, got %r" % (min_raters,))
    if timeout is not None and not float(timeout) > 0:
        raise ValueError("rating_timeout must be positive (or unset: wait), got %r" % (timeout,))
    return int(min_raters), None if timeout is None else float(timeout)


@dataclass
class Question:
    """The open question: the trial it is about, how many raters it needs, since when, for how long."""
    trial: int
    min_raters: int
    opened: float
    timeout: Optional[float] = None
    answers: List[dict] = field(default_factory=list)

    def answered_by(self, rater: str) -> bool:
        """True when `rater` answered this question already."""
        return any(a["rater"] == rater for a in self.answers)


class AnswerCollector:
    """One open question and its answers; thread-safe (`submit` from service threads, `wait_for` from the loop).

    The words of a subclass's messages: `answered`, what a question closes
    with when it has its raters ("rated", "compared"); `verb`, what a rater
    did ("rated"); `noun`, what the answers are ("ratings"); `nothing_open`,
    that nothing awaits them; `one_each`, the one-answer rule."""

    answered = "answered"
    verb = "answered"
    noun = "answers"
    nothing_open = "nothing awaits answers now"
    one_each = "one answer per rater"

    def __init__(self, clock: Callable[[], float] = time.monotonic,
                 on_change: Callable[[dict], None] = lambda snapshot: None):
        self._clock = clock
        self._on_change = on_change
        self._cond = threading.Condition()
        self._open: Optional[Question] = None
        self._finished: Dict[int, str] = {}    # trial -> answered | "timed out" | "cancelled"
        self._last: Optional[int] = None

    # -- the loop's side -----------------------------------------------------------------------
    def _open_question(self, question: Question) -> None:
        """Open `question` (its checks done by the subclass) and say so."""
        if int(question.min_raters) < 1:
            raise ValueError("min_raters must be at least 1, got %r" % (question.min_raters,))
        with self._cond:
            if self._open is not None:
                raise RuntimeError("trial %d is still open for %s" % (self._open.trial, self.noun))
            if question.trial in self._finished:
                raise ValueError("trial %d was asked about already" % question.trial)
            self._open = question
            snapshot = self._snapshot()
        self._on_change(snapshot)

    def wait_for(self, trial: int, should_stop: Callable[[], bool] = lambda: False,
                 poll: float = 0.2) -> List[dict]:
        """Block until the open question about `trial` has its raters; return the answers and close it.

        Raises AnswersTimedOut when its timeout has passed, RunCancelled when
        `should_stop()` says so or `cancel()` was called; either closes the
        question, so answers arriving later are refused as late."""
        failure = None
        with self._cond:
            current = self._require_open(trial)
            deadline = None if current.timeout is None else current.opened + current.timeout
            while len(current.answers) < current.min_raters:
                if self._open is not current or should_stop():     # cancel() closed it, or a stop
                    failure = ("cancelled", RunCancelled())
                    break
                remaining = poll if deadline is None else min(poll, deadline - self._clock())
                if remaining <= 0:
                    failure = ("timed out", self._timed_out("%d of %d raters %s trial %d within %g s" % (
                        len(current.answers), current.min_raters, self.verb, trial, current.timeout),
                        current.answers))
                    break
                self._cond.wait(remaining)
            answers = list(current.answers)
            snapshot = self._close(failure[0] if failure else self.answered) if self._open is current else None
        if snapshot is not None:
            self._on_change(snapshot)
        if failure:
            raise failure[1]
        return answers

    def cancel(self) -> None:
        """Close the open question as cancelled (the run stops); its waiter raises RunCancelled."""
        with self._cond:
            if self._open is None:
                return
            snapshot = self._close("cancelled")
        self._on_change(snapshot)

    def _timed_out(self, message, answers):
        return AnswersTimedOut(message, answers)

    def _require_open(self, trial):
        if self._open is None or self._open.trial != trial:
            raise RuntimeError("trial %d is not open for %s" % (trial, self.noun))
        return self._open

    def _close(self, how):
        self._finished[self._open.trial] = how
        self._last = self._open.trial
        self._open = None
        self._cond.notify_all()
        return self._snapshot()

    # -- the raters' side ----------------------------------------------------------------------
    def _count(self, current: Question, entry: dict, refusal) -> dict:
        """Count `entry` (it names its rater) for the open question, under the lock; `refusal` ("duplicate")
        when that rater answered it already. Returns the snapshot to announce."""
        if current.answered_by(entry["rater"]):
            raise refusal("duplicate", "rater %s has %s trial %d already (%s)"
                          % (entry["rater"], self.verb, current.trial, self.one_each))
        current.answers.append(entry)
        self._cond.notify_all()
        return self._snapshot()

    def _late(self, trial, refusal):
        """`refusal` ("late") for an answer about a closed question, else None."""
        if trial not in self._finished:
            return None
        current = self._open
        return refusal("late", "trial %d is finished (%s); %s" % (
            trial, self._finished[trial], "trial %d is open now" % current.trial
            if current is not None else self.nothing_open))

    def _not_awaiting(self, refusal):
        return refusal("not_awaiting", "%s%s" % (
            self.nothing_open, " (the last was trial %d)" % self._last if self._last is not None else ""))

    # -- what the pages show -------------------------------------------------------------------
    def snapshot(self) -> dict:
        """What the pages show: whether a question is open, who answered it, how long it waited, the last outcome."""
        with self._cond:
            return self._snapshot()

    def _snapshot(self):
        last = {"last_trial": self._last, "last_outcome": self._finished.get(self._last)}
        current = self._open
        if current is None:
            return dict({"awaiting": False, "trial": None}, **last)
        return dict({"awaiting": True, "trial": current.trial}, **self._question_snapshot(current),
                    min_raters=current.min_raters, raters=[a["rater"] for a in current.answers],
                    waiting_s=round(self._clock() - current.opened, 3), timeout_s=current.timeout, **last)

    def _question_snapshot(self, question) -> dict:
        """What the pages show of a question besides its trial, raters and times."""
        return {}
