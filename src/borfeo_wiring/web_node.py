"""web_node: the live console of a run, and the raters' page, over ROS.

It only listens and calls what exists: the topics borfeo/trials,
borfeo/actuator_state, borfeo/scores, camera/image_raw, borfeo/rating_request
and borfeo/run_state (latched: how the run stands, its end included); its
buttons use the actionlib client of borfeo/optimize, borfeo/cancel_run,
borfeo/set_expression and borfeo/submit_rating. The pages and the API are
borfeo_web's (no rospy).

Parameters: ~host (127.0.0.1), ~port (8080), ~token (saved: a LAN bind takes
the token kept in ~token_file, <runs_root>/web_token, made the first time;
new: a new one every start; else the token itself), ~camera_rate (frames
per second sent to browsers, 4), ~jpeg_quality (80), ~max_width (480: wider
frames are scaled down).
"""

import math
import os
import threading
import time

import actionlib
import cv2
import numpy as np
import rospy
from actionlib_msgs.msg import GoalStatus, GoalStatusArray
from sensor_msgs.msg import Image
from std_srvs.srv import Trigger

from borfeo.msg import (
    ActuatorState,
    ComparisonRequest,
    EmotionScores,
    OptimizeAction,
    OptimizeGoal,
    RatingRequest,
    RunState,
    Trial,
)
from borfeo.srv import (
    SetExpression,
    SetExpressionRequest,
    SubmitComparison,
    SubmitComparisonRequest,
    SubmitRating,
    SubmitRatingRequest,
)
from borfeo_ros.run.comparisons_collector import ComparisonRefused
from borfeo_ros.run.ratings_collector import RatingRefused, check_trial, check_value
from borfeo_ros.scoring.image_codec import ImageDecodeError, decode_image
from borfeo_web.access import TOKEN_FILE, reachable_address, resolve_access
from borfeo_web.console import ControlError, Controls, EventHub, connect, make_console_app
from borfeo_web.rundir import TrialFeed
from borfeo_web.server import ServerError, WebServer
from borfeo_web.state import ACTIVE, ConsoleState
from borfeo_wiring.params import runs_root
from borfeo_wiring.run_state import CANCEL
from borfeo_wiring.run_state import TOPIC as RUN_STATE
from borfeo_wiring.web_comparisons_msg import REQUEST as COMPARISON_REQUEST
from borfeo_wiring.web_comparisons_msg import SUBMIT as SUBMIT_COMPARISON
from borfeo_wiring.web_comparisons_msg import snapshot_from_msg as comparison_from_msg
from borfeo_wiring.web_ratings import REQUEST, SUBMIT, snapshot_from_msg

ACTION = "borfeo/optimize"
GOAL_ACTIVE = (GoalStatus.PENDING, GoalStatus.ACTIVE, GoalStatus.PREEMPTING, GoalStatus.RECALLING)


def trial_from_msg(msg):
    """A Trial message as the console's trial (run_dir and image: None when the message has none)."""
    return {"index": int(msg.index), "n_trials": int(msg.n_trials) or None, "emotion": msg.emotion,
            "run_dir": msg.run_dir or None,
            "image": msg.image or None, "phase": msg.phase, "status": msg.status or "ok",
            "failure": msg.failure or None, "failure_cause": msg.failure_cause or None,
            "objective": float(msg.objective), "best_objective": float(msg.best_objective),
            "best_index": int(msg.best_index), "values": list(bytearray(msg.values)),
            "scores": dict(zip(msg.scores.labels, (float(s) for s in msg.scores.scores))),
            "face_found": bool(msg.scores.face_found)}


class RosControls(Controls):
    """The console's buttons, over the existing ROS interfaces."""

    def __init__(self, state):
        self.state = state
        self.client = actionlib.SimpleActionClient(ACTION, OptimizeAction)
        self.lock = threading.Lock()
        self.statuses = []
        rospy.Subscriber(ACTION + "/status", GoalStatusArray, self._on_status, queue_size=1)

    def _on_status(self, msg):
        self.statuses = list(msg.status_list)

    def _goal_active(self):
        """The action server's own word (any client's goal), not the console's picture."""
        return any(s.status in GOAL_ACTIVE for s in self.statuses)

    def start_run(self, emotion, n_trials, seed):
        if self._goal_active() or self.state.live()["run"]["status"] in ACTIVE:
            raise ControlError("a run is going on: cancel it first")
        if not self.client.wait_for_server(rospy.Duration(3.0)):
            raise ControlError("no optimizer on %s (optimize.launch without emotion:= serves goals)"
                               % rospy.resolve_name(ACTION), 503)
        with self.lock:
            self.client.send_goal(OptimizeGoal(emotion=emotion, n_trials=n_trials, n_initial=0,
                                               seed=-1 if seed is None else seed))
        return "goal sent: %s, %d trials%s" % (emotion, n_trials, "" if seed is None else ", seed %d" % seed)

    def cancel_run(self):
        """Through the optimizer's own cancel: it stops a run however it was started
        (a goal from any client, or the node's ~emotion, which has no goal)."""
        try:
            rospy.wait_for_service(CANCEL, 3.0)
            answer = rospy.ServiceProxy(CANCEL, Trigger)()
        except rospy.ROSException:
            raise ControlError("no optimizer offers %s: is optimizer_node running?" % rospy.resolve_name(CANCEL), 503)
        except rospy.ServiceException as e:
            raise ControlError("%s failed: %s" % (rospy.resolve_name(CANCEL), e), 503)
        if not answer.success:
            raise ControlError(answer.message, 409)
        return answer.message

    def set_expression(self, name):
        try:
            rospy.wait_for_service("borfeo/set_expression", 3.0)
            answer = rospy.ServiceProxy("borfeo/set_expression", SetExpression)(SetExpressionRequest(name=name))
        except (rospy.ROSException, rospy.ServiceException) as e:
            raise ControlError("borfeo/set_expression is not available: %s" % e, 503)
        if not answer.success:
            raise ControlError(answer.message, 409)
        return answer.message or "moved to %s" % name

    def submit_rating(self, trial, rater, ratings):
        check_trial(trial)
        if not isinstance(ratings, dict) or not ratings:
            raise RatingRefused("bad_request", "ratings must be an object of emotion -> 1..7, e.g. {\"sadness\": 5}")
        if not isinstance(rater, str):
            raise RatingRefused("bad_rater", "rater must be a string id, got %r" % (rater,))
        values = {e: check_value(e, v) for e, v in ratings.items()}
        answer = _submit(SUBMIT, SubmitRating, SubmitRatingRequest(
            trial=trial, rater=rater, emotions=list(values), values=list(values.values())),
            RatingRefused, "ratings", "human or blend")
        return {"rater": rater, "ratings": values, "time": answer.time}

    def submit_comparison(self, trial, other, rater, choice):
        """An answer the console has checked (borfeo_web.comparisons), to the optimizer's service."""
        answer = _submit(SUBMIT_COMPARISON, SubmitComparison, SubmitComparisonRequest(
            trial=trial, other=other, rater=rater, choice=choice), ComparisonRefused, "comparisons", "preference")
        return {"trial": trial, "other": other, "rater": rater, "choice": choice, "time": answer.time}


def _submit(name, service_type, request, refusal, what, objectives):
    """The optimizer's answer to people's answer `request` on service `name`, once accepted;
    `refusal(code, message)` when it is refused or no run asks for `what` (no such service)."""
    try:
        rospy.wait_for_service(name, 1.0)
        answer = rospy.ServiceProxy(name, service_type)(request)
    except rospy.ROSException:
        raise refusal("not_awaiting", "no run awaits %s (the optimizer offers no %s: is its objective %s?)"
                      % (what, rospy.resolve_name(name), objectives))
    except rospy.ServiceException as e:
        raise ControlError("%s failed: %s" % (rospy.resolve_name(name), e), 503)
    if not answer.accepted:
        raise refusal(answer.code, answer.message)
    return answer


class WebNode:
    def __init__(self):
        p = rospy.get_param
        host = str(p("~host", "127.0.0.1"))
        self.access = resolve_access(host, int(p("~port", 8080)), str(p("~token", "saved")),
                                     str(p("~token_file", "") or os.path.join(runs_root(), TOKEN_FILE)),
                                     reachable_address(host))
        self.camera_period = 1.0 / max(0.1, float(p("~camera_rate", 4.0)))
        self.jpeg_quality = int(p("~jpeg_quality", 80))
        self.max_width = int(p("~max_width", 480))
        self.state = ConsoleState()
        self.feed = TrialFeed(self.state)
        self._other_runs = set()     # run directories whose trials were heard and not shown
        self.hub = EventHub()
        self.controls = RosControls(self.state)
        self.server = WebServer(make_console_app(self.state, self.controls, self.hub), self.access)
        connect(self.state, self.server, self.hub)
        self._last_frame = 0.0

    def start(self):
        self.server.start()
        rospy.Subscriber("borfeo/trials", Trial, self._on_trial, queue_size=100)
        rospy.Subscriber("borfeo/actuator_state", ActuatorState, self._on_actuator, queue_size=1)
        rospy.Subscriber("borfeo/scores", EmotionScores, self._on_scores, queue_size=1)
        rospy.Subscriber(REQUEST, RatingRequest, self._on_rating_request, queue_size=10)
        rospy.Subscriber(COMPARISON_REQUEST, ComparisonRequest, self._on_comparison_request, queue_size=10)
        rospy.Subscriber(RUN_STATE, RunState, self._on_run_state, queue_size=10)
        rospy.Subscriber("camera/image_raw", Image, self._on_image, queue_size=1, buff_size=2 ** 24)
        links = self.access.links(self.server.port)
        self.state.set_links(links)
        message = "borfeo console: open %s (raters: %s)" % (links["console"], links["rate"])
        if self.access.token_file:
            message += "; the token is kept in %s (delete it for a new one)" % self.access.token_file
        rospy.loginfo(message)
        print(message, flush=True)
        # For tools and tests that start the node on port 0 (any free port).
        rospy.set_param("~bound_port", self.server.port)
        if self.access.needs_token:
            rospy.loginfo("web_node: bound to %s, reachable from other machines: every request needs the "
                          "token above (ROS 1 itself has no authentication)", self.access.host)

    def stop(self):
        self.server.stop()

    # -- callbacks (rospy threads) ---------------------------------------------------------------
    def _on_run_state(self, msg):
        best = None
        if msg.best_index >= 0 and math.isfinite(msg.best_objective):
            best = {"index": int(msg.best_index), "objective": float(msg.best_objective), "rule": msg.best_rule}
        self.state.run_update(msg.state, emotion=msg.emotion or None, n_trials=int(msg.n_trials) or None,
                              source=msg.source or None, run_dir=msg.run_dir or None, message=msg.message,
                              best=best, report=msg.report or None)
        if msg.run_dir:
            self.feed.follow(msg.run_dir)   # a console started mid-run, or a resume: the trials so far

    def _on_trial(self, msg):
        trial = trial_from_msg(msg)
        if not self.feed.trial(trial):
            if trial["run_dir"] not in self._other_runs:
                self._other_runs.add(trial["run_dir"])
                rospy.logwarn("web_node: borfeo/trials carries trials of another run (%s) than the one "
                              "the console follows (%s): they are not shown", trial["run_dir"], self.state.run_dir())

    def _on_actuator(self, msg):
        error = msg.last_error
        fault = getattr(msg, "fault", "")
        self.state.set_actuator(list(bytearray(msg.target)), list(bytearray(msg.measured)), msg.moving,
                                fault or error)

    def _on_scores(self, msg):
        self.state.set_scores(dict(zip(msg.labels, msg.scores)), msg.face_found)

    def _on_rating_request(self, msg):
        self.state.set_ratings(snapshot_from_msg(msg))

    def _on_comparison_request(self, msg):
        self.state.set_comparison(comparison_from_msg(msg))

    def _on_image(self, msg):
        now = time.monotonic()
        if now - self._last_frame < self.camera_period:
            return
        self._last_frame = now
        try:
            bgr = decode_image(msg.encoding, msg.height, msg.width, msg.step, msg.data, msg.is_bigendian)
        except ImageDecodeError as e:
            self.state.set_error("camera: %s" % e, "camera")
            return
        if bgr.shape[1] > self.max_width:  # the page shows it small: fewer pixels to send and decode
            height = int(round(bgr.shape[0] * self.max_width / float(bgr.shape[1])))
            bgr = cv2.resize(bgr, (self.max_width, height), interpolation=cv2.INTER_AREA)
        ok, jpeg = cv2.imencode(".jpg", np.ascontiguousarray(bgr), [cv2.IMWRITE_JPEG_QUALITY, self.jpeg_quality])
        if ok:
            self.state.set_camera(jpeg.tobytes(), msg.header.stamp.to_sec())


def main():
    rospy.init_node("web_node")
    try:
        node = WebNode()
        node.start()
    except (ValueError, ServerError) as e:
        rospy.logfatal("web_node: %s", e)
        raise SystemExit(2)
    rospy.on_shutdown(node.stop)
    rospy.spin()
