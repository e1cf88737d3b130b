"""Human ratings over ROS: the optimizer's RatingCollector as a service and a latched topic.

optimizer_node (objective human or blend) creates one RatingService: raters'
tools call `borfeo/submit_rating` (SubmitRating), and `borfeo/rating_request`
(RatingRequest, latched) says which trial awaits ratings. The collector is
the one place that decides whether a rating counts; the web console and a
lab's own scripts are just callers. `AnswerService` is what it shares with
web_comparisons.ComparisonService (objective preference).
"""

import rospy

from borfeo.msg import RatingRequest
from borfeo.srv import SubmitRating, SubmitRatingResponse
from borfeo_ros.run.ratings_collector import RatingCollector, RatingRefused

SUBMIT = "borfeo/submit_rating"
REQUEST = "borfeo/rating_request"


def request_fields(snapshot):
    """The fields a RatingRequest and a ComparisonRequest share, from an answer collector's snapshot
    (0 and '' where nothing is open; last_trial -1: none yet)."""
    last = snapshot.get("last_trial")
    return dict(awaiting=bool(snapshot.get("awaiting")), trial=int(snapshot.get("trial") or 0),
                emotion=snapshot.get("emotion") or "", min_raters=int(snapshot.get("min_raters") or 0),
                raters=list(snapshot.get("raters") or []), waiting_seconds=float(snapshot.get("waiting_s") or 0.0),
                timeout_seconds=float(snapshot.get("timeout_s") or 0.0), last_trial=-1 if last is None else int(last),
                last_outcome=snapshot.get("last_outcome") or "")


def request_msg(snapshot):
    """The RatingCollector's snapshot as a RatingRequest."""
    return RatingRequest(emotions=list(snapshot.get("emotions") or []), **request_fields(snapshot))


def snapshot_from_msg(msg):
    """The collector's snapshot, back from a RatingRequest (for the console)."""
    snapshot = {"awaiting": bool(msg.awaiting), "trial": int(msg.trial) if msg.awaiting else None,
                "last_trial": None if msg.last_trial < 0 else int(msg.last_trial),
                "last_outcome": msg.last_outcome or None}
    if msg.awaiting:
        snapshot.update(emotion=msg.emotion, emotions=list(msg.emotions), min_raters=int(msg.min_raters),
                        raters=list(msg.raters), waiting_s=float(msg.waiting_seconds),
                        timeout_s=float(msg.timeout_seconds) or None)
    return snapshot


class AnswerService:
    """A collector of people's answers over ROS: its snapshot latched on `topic` whenever it changes,
    its submit offered as `service`. `to_msg(snapshot)` is the topic's message; `answer(req)` the
    service's handler, called with the collector."""

    def __init__(self, collector_type, topic, msg_type, to_msg, service, srv_type):
        self.pub = rospy.Publisher(topic, msg_type, queue_size=10, latch=True)
        self.collector = collector_type(on_change=lambda snap: self.pub.publish(to_msg(snap)))
        self.pub.publish(to_msg(self.collector.snapshot()))
        self.service = rospy.Service(service, srv_type, self._submit)

    def _submit(self, req):
        raise NotImplementedError

    def shutdown(self):
        """Stop offering the service (the latched topic stays with the node)."""
        self.service.shutdown()


class RatingService(AnswerService):
    """The RatingCollector as borfeo/submit_rating and the latched borfeo/rating_request."""

    def __init__(self):
        super().__init__(RatingCollector, REQUEST, RatingRequest, request_msg, SUBMIT, SubmitRating)

    def _submit(self, req):
        if len(req.emotions) != len(req.values):
            return SubmitRatingResponse(accepted=False, code="bad_request",
                                        message="emotions and values must be lists of the same length")
        try:
            entry = self.collector.submit(int(req.trial), req.rater, dict(zip(req.emotions, req.values)))
        except RatingRefused as e:
            return SubmitRatingResponse(accepted=False, code=e.code, message=e.message)
        return SubmitRatingResponse(accepted=True, code="", message="rating of trial %d by %s counted" % (
            req.trial, req.rater), time=entry["time"])
