"""web_node: the live console of a run, and the raters' page, over ROS.

It only listens and calls what exists: the topics borfeo/trials,
borfeo/actuator_state, borfeo/scores, camera/image_raw, borfeo/rating_request
and the borfeo/optimize action's goal/result topics; its buttons use the
actionlib client of borfeo/optimize, /borfeo/set_expression and
/borfeo/submit_rating. The pages and the API are borfeo_web's (no rospy).

Parameters: ~host (127.0.0.1), ~port (8080), ~token (a LAN bind gets one
generated), ~camera_rate (frames per second sent to browsers, 4),
~jpeg_quality (80), ~max_width (480: wider frames are scaled down).
"""

import threading
import time

import actionlib
import cv2
import numpy as np
import rospy
from actionlib_msgs.msg import GoalStatus, GoalStatusArray
from sensor_msgs.msg import Image

from borfeo.msg import (ActuatorState, EmotionScores, OptimizeAction, OptimizeActionGoal, OptimizeActionResult,
                        OptimizeGoal, RatingRequest, Trial)
from borfeo.srv import SetExpression, SetExpressionRequest, SubmitRating, SubmitRatingRequest
from borfeo_ros.run.ratings_collector import RatingRefused, check_trial, check_value
from borfeo_ros.scoring.image_codec import ImageDecodeError, decode_image
from borfeo_web.access import resolve_access
from borfeo_web.console import ControlError, Controls, EventHub, connect, make_console_app
from borfeo_web.rundir import find_run_dir, trial_record
from borfeo_web.server import ServerError, WebServer
from borfeo_web.state import ConsoleState
from borfeo_wiring.params import runs_root
from borfeo_wiring.web_ratings import REQUEST, SUBMIT, snapshot_from_msg

ACTION = "borfeo/optimize"
ACTIVE = (GoalStatus.PENDING, GoalStatus.ACTIVE, GoalStatus.PREEMPTING, GoalStatus.RECALLING)
STATUS = {GoalStatus.SUCCEEDED: "succeeded", GoalStatus.PREEMPTED: "cancelled", GoalStatus.RECALLED: "cancelled",
          GoalStatus.ABORTED: "aborted", GoalStatus.REJECTED: "aborted"}


def trial_from_msg(msg):
    return {"index": int(msg.index), "emotion": msg.emotion, "phase": msg.phase, "status": msg.status or "ok",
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
        return any(s.status in ACTIVE for s in self.statuses)

    def _own_run(self):
        """A run the optimizer started itself (~emotion): it has no goal to cancel."""
        run = self.state.live()["run"]
        return run["status"] == "running" and run["source"] == "observed"

    def start_run(self, emotion, n_trials, seed):
        if self._goal_active() or self._own_run():
            raise ControlError("a run is going on: cancel it first")
        if not self.client.wait_for_server(rospy.Duration(3.0)):
            raise ControlError("no optimizer on %s (optimize.launch without emotion:= serves goals)"
                               % rospy.resolve_name(ACTION), 503)
        with self.lock:
            self.client.send_goal(OptimizeGoal(emotion=emotion, n_trials=n_trials, n_initial=0,
                                               seed=-1 if seed is None else seed))
        return "goal sent: %s, %d trials%s" % (emotion, n_trials, "" if seed is None else ", seed %d" % seed)

    def cancel_run(self):
        if not self._goal_active():
            if self._own_run():
                raise ControlError("this run was started by the optimizer's ~emotion, not by a goal: "
                                   "stop it where it was launched")
            raise ControlError("no run is going on")
        if not self.client.wait_for_server(rospy.Duration(3.0)):
            raise ControlError("no optimizer on %s" % rospy.resolve_name(ACTION), 503)
        # Every goal on the server: the run may have been started by another client.
        self.client.cancel_all_goals()
        return "cancel sent; the run stops after its current trial"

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
        try:
            rospy.wait_for_service(SUBMIT, 1.0)
            answer = rospy.ServiceProxy(SUBMIT, SubmitRating)(SubmitRatingRequest(
                trial=trial, rater=rater, emotions=list(values), values=list(values.values())))
        except rospy.ROSException:
            raise RatingRefused("not_awaiting", "no run awaits ratings (the optimizer offers no %s: "
                                "is its objective human or blend?)" % rospy.resolve_name(SUBMIT))
        except rospy.ServiceException as e:
            raise ControlError("%s failed: %s" % (rospy.resolve_name(SUBMIT), e), 503)
        if not answer.accepted:
            raise RatingRefused(answer.code, answer.message)
        return {"rater": rater, "ratings": values, "time": answer.time}


class WebNode:
    def __init__(self):
        p = rospy.get_param
        self.access = resolve_access(str(p("~host", "127.0.0.1")), int(p("~port", 8080)), str(p("~token", "")))
        self.camera_period = 1.0 / max(0.1, float(p("~camera_rate", 4.0)))
        self.jpeg_quality = int(p("~jpeg_quality", 80))
        self.max_width = int(p("~max_width", 480))
        self.optimizer_ns = p("~optimizer", "/optimizer_node")
        self.runs_root = runs_root()
        self.state = ConsoleState()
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
        rospy.Subscriber(ACTION + "/goal", OptimizeActionGoal, self._on_goal, queue_size=10)
        rospy.Subscriber(ACTION + "/result", OptimizeActionResult, self._on_result, queue_size=10)
        rospy.Subscriber("camera/image_raw", Image, self._on_image, queue_size=1, buff_size=2 ** 24)
        message = "borfeo console: open %s (raters: %s)" % (self.server.url, self.access.url(
            port=self.server.port, path="/rate"))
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
    def _on_goal(self, msg):
        goal = msg.goal
        n_trials = int(goal.n_trials) or int(rospy.get_param(self.optimizer_ns + "/n_trials", 100))
        self.state.run_started(goal.emotion or None, n_trials, "action")

    def _on_result(self, msg):
        status = STATUS.get(msg.status.status, "aborted")
        self.state.run_ended(status, msg.result.message or msg.status.text, msg.result.run_dir or None)

    def _on_trial(self, msg):
        trial = trial_from_msg(msg)
        self.state.add_trial(trial)
        run = self.state.live()["run"]
        if run["n_trials"] is None:  # a run this node did not see start (the optimizer's ~emotion)
            self.state.set_n_trials(int(msg.n_trials) or None)
        run_dir = run["run_dir"]
        if run_dir is None and run["started"] is not None:
            run_dir = find_run_dir(self.runs_root, trial["emotion"], run["started"])
            if run_dir:
                self.state.set_run_dir(run_dir)
        record = trial_record(run_dir, trial["index"]) if run_dir else None
        if record:
            self.state.annotate_trial(trial["index"], **record)

    def _on_actuator(self, msg):
        error = msg.last_error
        fault = getattr(msg, "fault", "")
        self.state.set_actuator(list(bytearray(msg.target)), list(bytearray(msg.measured)), msg.moving,
                                fault or error)

    def _on_scores(self, msg):
        self.state.set_scores(dict(zip(msg.labels, msg.scores)), msg.face_found)

    def _on_rating_request(self, msg):
        self.state.set_ratings(snapshot_from_msg(msg))
        run = self.state.live()["run"]
        if run["status"] == "running" and run["n_trials"] is None:
            self.state.set_n_trials(int(rospy.get_param(self.optimizer_ns + "/n_trials", 0)) or None)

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
