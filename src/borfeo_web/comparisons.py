"""People's pairwise choices through the console: the shape of an answer and its refusals' statuses.

`POST /api/comparisons` answers "which of these two faces looks more
<emotion>?" for the pair the run asks about. The console checks the answer's
shape here, with the comparison collector's own checks, before anything is
handed on (so a malformed answer never reaches ROS); whether it counts (the
pair still open, the rater's first answer) is the optimizer's decision, and
its refusal codes (SubmitComparison.srv's) come back as they are.
"""

from __future__ import annotations

from typing import Tuple

from borfeo_ros.run.answer_collector import check_index, check_rater
from borfeo_ros.run.comparisons_collector import REFUSAL_CODES, ComparisonRefused
from borfeo_ros.run.preference import CHOICES

FIELDS = ("trial", "other", "rater", "choice")
# A refusal that is the caller's mistake is 400; one that is about the run's state, 409.
COMPARISON_STATUS = {code: 400 if code.startswith("bad_") else 409 for code in REFUSAL_CODES}


def check_comparison(body: dict) -> Tuple[int, int, str, str]:
    """(trial, other, rater, choice) of an answer's JSON object; ComparisonRefused naming what
    is wrong (an unknown or missing field, a wrong type, a rater id or choice not allowed)."""
    unknown = sorted(set(body) - set(FIELDS))
    if unknown:
        raise ComparisonRefused("bad_request", "unknown field(s) %s; expected %s" % (
            ", ".join(unknown), ", ".join(FIELDS)))
    missing = [f for f in FIELDS if f not in body]
    if missing:
        raise ComparisonRefused("bad_request", "missing field(s) %s" % ", ".join(missing))
    trial, other = check_index(body["trial"], "trial", ComparisonRefused), check_index(body["other"], "other",
                                                                                       ComparisonRefused)
    if trial == other:
        raise ComparisonRefused("bad_request", "trial and other must be two different trials, got %d twice" % trial)
    rater, choice = check_rater(body["rater"], ComparisonRefused), body["choice"]
    if not isinstance(choice, str) or choice not in CHOICES:
        raise ComparisonRefused("bad_choice", "choice must be one of %s (trial: the new face, other: the "
                                "earlier one, tie: about the same), got %r" % (", ".join(CHOICES), choice))
    return trial, other, rater, choice
