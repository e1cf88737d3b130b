"""People's choices between two faces over ROS: the optimizer's ComparisonCollector as a service and a topic.

optimizer_node (objective preference or preference_blend) creates one
ComparisonService: raters' tools call `borfeo/submit_comparison`
(SubmitComparison: trial, other, rater, choice), and
`borfeo/comparison_request` (ComparisonRequest, latched) says which pair
awaits answers, with both photos' paths under the run directory. The
collector decides whether an answer counts; the web console is a caller.
"""

from borfeo.msg import ComparisonRequest
from borfeo.srv import SubmitComparison, SubmitComparisonResponse
from borfeo_ros.run.comparisons_collector import ComparisonCollector, ComparisonRefused
from borfeo_wiring.web_comparisons_msg import REQUEST, SUBMIT
from borfeo_wiring.web_ratings import AnswerService, request_fields


def request_msg(snapshot):
    """The ComparisonCollector's snapshot as a ComparisonRequest (the photos '' where no pair is open)."""
    return ComparisonRequest(other=int(snapshot.get("other") or 0), trial_image=snapshot.get("trial_image") or "",
                             other_image=snapshot.get("other_image") or "", **request_fields(snapshot))


class ComparisonService(AnswerService):
    """The ComparisonCollector as borfeo/submit_comparison and the latched borfeo/comparison_request."""

    def __init__(self):
        super().__init__(ComparisonCollector, REQUEST, ComparisonRequest, request_msg, SUBMIT, SubmitComparison)

    def _submit(self, req):
        try:
            entry = self.collector.submit(int(req.trial), int(req.other), req.rater, req.choice)
        except ComparisonRefused as e:
            return SubmitComparisonResponse(accepted=False, code=e.code, message=e.message)
        return SubmitComparisonResponse(accepted=True, code="", message="%s's choice between trials %d and %d "
                                        "counted" % (req.rater, req.trial, req.other), time=entry["time"])
