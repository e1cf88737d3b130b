"""The loop's scorer for objective preference and preference_blend: the face beside an earlier one.

`ComparedScorer(not_before)` scores the frame with the machine scorer (the
photo, and the machine's scores the log keeps), saves the photo through the
run log at once (the raters' pages show it from the run directory, so it is
on disk before the pair opens; the loop does not save it again), asks the
PreferenceProposer which earlier trial to compare it with, opens that pair
in the ComparisonCollector and waits for `min_raters` answers. It returns a
`ComparedScore` that carries the answers; the loop tells them to the
proposer, which values the trial (preference_optimizer).

* the run's first trial has no earlier one: nothing is asked, it is told
  with no answers;
* a pair too few raters answered before `timeout` is a failed trial
  (failure_cause "rating") with its photo, its machine scores and the
  answers that came, and is not told;
* preference asks people whatever the detector says (face_found is true:
  people saw the face); preference_blend needs the machine's score, so a
  frame without a face goes back to the loop, which looks again, as with
  no people.
"""

from dataclasses import dataclass
from typing import Callable, List, Optional, Sequence, Tuple

from .answer_collector import check_wait
from .comparisons_collector import ComparisonCollector, ComparisonsTimedOut
from .objective import PREFERENCE, PREFERENCE_BLEND
from .ports import Score
from .ratings_collector import RatedScore, score_fields


@dataclass
class ComparedScore(RatedScore):
    """A Score shown to people beside an earlier trial; `comparisons` their answers (None: not told)."""

    comparisons: Optional[List[dict]] = None


class ComparedScorer:
    """The loop's `score(not_before)` for objective preference or preference_blend.

    `machine_score(not_before)` is the machine scorer; `trial()` the index
    and params of the trial being scored (OptimizationRun.trial_in_progress);
    `log` the run's RunLog (its save_image and trial records); `proposer`
    the run's PreferenceProposer (its partner_for)."""

    def __init__(self, collector: ComparisonCollector, machine_score: Callable[[float], Score], proposer, log,
                 emotion: str, objective: str = PREFERENCE, min_raters: int = 1, timeout: Optional[float] = None,
                 trial: Callable[[], Tuple[int, Sequence[int]]] = lambda: (0, []),
                 images: Callable[[int], str] = lambda index: "",
                 should_stop: Callable[[], bool] = lambda: False):
        if objective not in (PREFERENCE, PREFERENCE_BLEND):
            raise ValueError("objective must be %s or %s, got %r" % (PREFERENCE, PREFERENCE_BLEND, objective))
        self.min_raters, self.timeout = check_wait(min_raters, timeout)
        self.collector = collector
        self.machine_score = machine_score
        self.proposer = proposer
        self.log = log
        self.emotion = emotion
        self.objective = objective
        self.trial = trial
        self.images = images
        self.should_stop = should_stop

    def __call__(self, not_before: float) -> ComparedScore:
        """The trial's ComparedScore: the machine's scores, the photo's path and people's answers."""
        index, params = self.trial()
        machine = self.machine_score(not_before)
        fields = score_fields(machine)
        if self.objective == PREFERENCE_BLEND and not machine.face_found:
            return ComparedScore(**fields)         # the loop looks again, as without people
        fields["face_found"] = True                # people are shown the face: a failure now is theirs
        image = self.log.save_image(index, machine.image) if machine.image is not None else None
        fields["image"] = None                     # saved: the loop keeps its path, not the pixels
        other = self.proposer.partner_for(params)
        part = {"image": image, "partner": other, "comparisons": [],
                "machine": {"face_found": bool(machine.face_found), "backend": machine.backend}}
        if other is None:
            return ComparedScore(record=part, comparisons=[], **fields)
        self.collector.open(index, other, self.emotion, image or "", self.images(other), self.min_raters,
                            self.timeout)
        try:
            answers = self.collector.wait_for(index, self.should_stop)
        except ComparisonsTimedOut as e:
            part["comparisons"] = e.answers
            fields.update(failure_cause="rating", message="too few comparisons: %s" % e)
            return ComparedScore(record=part, **fields)
        part["comparisons"] = answers
        return ComparedScore(record=part, comparisons=answers, **fields)
