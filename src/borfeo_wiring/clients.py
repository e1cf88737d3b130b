"""The optimizer's view of the robot and the scorer, over ROS.

They implement the interfaces that borfeo_ros.run_loop expects, turning
timeouts and refusals into RobotUnavailable / ScorerUnavailable.
"""

import collections
import threading

import numpy as np
import rospy
from sensor_msgs.msg import Image

from borfeo.msg import ActuatorCommand, ActuatorState
from borfeo.srv import ScoreImage, ScoreImageRequest
from borfeo_ros.run_loop import RobotUnavailable, Score, ScorerUnavailable
from borfeo_ros.scoring.image_codec import ImageDecodeError, decode_image


class BridgeClient:
    """Commands poses through robot_bridge and waits until the face is there."""

    def __init__(self, move_timeout=10.0, require_feedback=True):
        self.move_timeout = float(move_timeout)
        self.require_feedback = require_feedback
        self.cond = threading.Condition()
        self.state = None
        self.pub = rospy.Publisher("borfeo/command", ActuatorCommand, queue_size=5)
        rospy.Subscriber("borfeo/actuator_state", ActuatorState, self._on_state, queue_size=20)

    def _on_state(self, msg):
        with self.cond:
            self.state = msg
            self.cond.notify_all()

    def wait_connected(self, timeout=30.0):
        deadline = rospy.get_time() + timeout
        with self.cond:
            while self.state is None or self.pub.get_num_connections() == 0:
                if rospy.is_shutdown() or rospy.get_time() > deadline:
                    raise RobotUnavailable("robot_bridge is not running (no borfeo/actuator_state)")
                self.cond.wait(0.1)

    def start_move(self, values, duration=0.0):
        self._sent = (list(values), rospy.Time.now())
        with self.cond:
            self._previous_error = self.state.last_error if self.state else ""
        self.pub.publish(ActuatorCommand(values=bytes(values), duration=duration, source="optimizer"))

    def _wait(self, values, since):
        deadline = rospy.get_time() + self.move_timeout
        with self.cond:
            while True:
                s = self.state
                if s is not None and s.header.stamp >= since:
                    if s.last_error != self._previous_error and "refused" in s.last_error:
                        raise RobotUnavailable(s.last_error)
                    if not s.moving and list(bytearray(s.target)) == list(values):
                        if self.require_feedback and not s.measured:
                            raise RobotUnavailable("the controller is not answering: %s"
                                                   % (s.last_error or "no potentiometer feedback"))
                        return s.header.stamp.to_sec()
                if rospy.is_shutdown():
                    raise RobotUnavailable("shutting down")
                if rospy.get_time() > deadline:
                    raise RobotUnavailable("the face did not reach the pose within %.1f s" % self.move_timeout)
                self.cond.wait(0.02)

    def move(self, values):
        self.start_move(values)
        return self._wait(values, self._sent[1])

    def wait_idle(self):
        values, since = self._sent
        return self._wait(values, since)


class ScorerClient:
    """Scores camera frames through /borfeo/score; keeps the scored frame."""

    def __init__(self, n_frames=3, timeout=10.0, keep_frames=60):
        self.n_frames = int(n_frames)
        self.timeout = float(timeout)
        self.frames = collections.deque(maxlen=keep_frames)
        self.lock = threading.Lock()
        self.proxy = rospy.ServiceProxy("borfeo/score", ScoreImage, persistent=False)
        rospy.Subscriber("camera/image_raw", Image, self._on_frame, queue_size=2, buff_size=2 ** 24)

    def _on_frame(self, msg):
        with self.lock:
            self.frames.append(msg)

    def wait_ready(self, timeout=60.0):
        try:
            rospy.wait_for_service(self.proxy.resolved_name, timeout)
        except rospy.ROSException:
            raise ScorerUnavailable("the scorer service %s is not available" % self.proxy.resolved_name)

    def frame_at(self, stamp):
        """The scored frame (by stamp); the nearest one if this node missed it."""
        with self.lock:
            if not self.frames:
                return None
            msg = min(self.frames, key=lambda m: abs((m.header.stamp - stamp).to_sec()))
        try:
            return decode_image(msg.encoding, msg.height, msg.width, msg.step, msg.data)
        except ImageDecodeError:
            return None

    def __call__(self, not_before):
        req = ScoreImageRequest(n_frames=self.n_frames, not_before=rospy.Time.from_sec(not_before))
        try:
            # A scorer that is gone shows at once; a slow answer is bounded by
            # the scorer's own frame timeout.
            rospy.wait_for_service(self.proxy.resolved_name, min(2.0, self.timeout))
            resp = self.proxy(req)
        except (rospy.ROSException, rospy.ServiceException) as e:
            raise ScorerUnavailable(str(e))
        if not resp.success:
            raise ScorerUnavailable(resp.message)
        s = resp.scores
        return Score(np.asarray(s.scores, dtype=float), bool(s.face_found), self.frame_at(s.header.stamp),
                     s.backend, resp.message, capture_s=resp.wait_seconds, inference_s=resp.inference_seconds,
                     frame_stamp=s.header.stamp.to_sec())
