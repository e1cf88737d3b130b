"""The optimizer's view of the robot and the scorer, over ROS.

They implement the run loop's ports (borfeo_ros.run.ports: BridgeClient is a
PausingRobot, ScorerClient a Scorer), turning timeouts, refusals and anything
the run did not do itself into RobotUnavailable, RobotFault, FaceTaken,
TrialInvalid or ScorerUnavailable (RobotShutdown when this node is shutting
down: the bridge then takes the face to neutral itself).
"""

import threading

import cv2
import numpy as np
import rospy
from sensor_msgs.msg import Image

from borfeo.msg import ActuatorState
from borfeo.srv import FaceLease, LockFaceBox, ScoreImage, ScoreImageRequest, SetExpression
from borfeo_ros.robot.bridge_core import EMERGENCY, describe_off
from borfeo_ros.run.ports import (
    Arrival,
    FaceTaken,
    RobotFault,
    RobotShutdown,
    RobotUnavailable,
    Score,
    ScorerUnavailable,
    TrialInvalid,
)
from borfeo_ros.scoring.frame_buffer import FrameBuffer
from borfeo_ros.scoring.image_codec import ImageDecodeError, decode_image
from borfeo_wiring.images import bgr_to_image_msg


class BridgeClient:
    """Moves the face through robot_bridge, holding it for one run (the lease),
    and trusts a pose only as far as the bridge measured it."""

    def __init__(self, move_timeout=10.0, lease_ttl=5.0):
        self.move_timeout = float(move_timeout)
        self.lease_ttl = float(lease_ttl)
        self.cond = threading.Condition()
        self.state = None
        self.lease, self.holder, self.lost = "", "", ""
        self._renewal = None
        self._pending = None           # (move_id, values, time sent)
        rospy.Subscriber("borfeo/actuator_state", ActuatorState, self._on_state, queue_size=20)
        self.set_pose = rospy.ServiceProxy("borfeo/set_expression", SetExpression)
        self.lease_service = rospy.ServiceProxy("borfeo/lease", FaceLease)

    def _on_state(self, msg):
        with self.cond:
            self.state = msg
            self.cond.notify_all()

    def wait_connected(self, timeout=30.0):
        """robot_bridge is up and, if the robot has feedback, the controller answers."""
        deadline = rospy.get_time() + timeout
        try:
            rospy.wait_for_service(self.set_pose.resolved_name, timeout)
        except rospy.ROSException:
            raise RobotUnavailable("robot_bridge is not running (no %s)" % self.set_pose.resolved_name)
        with self.cond:
            while self.state is None or self.state.arrival == "no_feedback":
                if rospy.is_shutdown() or rospy.get_time() > deadline:
                    if self.state is None:
                        raise RobotUnavailable("robot_bridge is not running (no borfeo/actuator_state)")
                    raise RobotUnavailable(self.state.feedback_problem or "no feedback from the controller")
                self.cond.wait(0.1)

    # ---- the lease --------------------------------------------------------
    def take_face(self, holder):
        """Take the lease; a busy face is waited for one lease time (a run that
        crashed holds it until its lease expires), then refused."""
        deadline = rospy.get_time() + self.lease_ttl + 1.0
        while True:
            try:
                resp = self.lease_service(holder=holder, ttl=self.lease_ttl)
            except (rospy.ROSException, rospy.ServiceException) as e:
                raise RobotUnavailable("cannot take the face: %s" % e)
            if resp.success:
                break
            if rospy.get_time() > deadline or rospy.is_shutdown():
                raise FaceTaken(resp.message)
            rospy.logwarn_throttle(5.0, "waiting for the face: %s" % resp.message)
            rospy.sleep(0.5)
        self.lease, self.holder, self.lost = resp.lease, holder, ""
        self._renewal = rospy.Timer(rospy.Duration(self.lease_ttl / 3.0), self._renew)

    def _renew(self, _event):
        try:
            resp = self.lease_service(lease=self.lease, ttl=self.lease_ttl)
            ok, message = resp.success, resp.message
        except (rospy.ROSException, rospy.ServiceException) as e:
            ok, message = False, "robot_bridge did not answer the renewal: %s" % e
        if not ok and self.lease:
            with self.cond:
                self.lost = message
                self.cond.notify_all()

    def release_face(self):
        if self._renewal is not None:
            self._renewal.shutdown()
            self._renewal = None
        if self.lease and not self.lost:
            try:
                self.lease_service(lease=self.lease, release=True)
            except (rospy.ROSException, rospy.ServiceException):
                pass                   # the lease expires by itself
        self.lease = ""

    # ---- moves --------------------------------------------------------------
    def _refusal(self, resp):
        if resp.refused == "emergency":
            return FaceTaken("the operator stopped the face (emergency neutral): %s" % resp.message)
        if resp.refused == "fault":
            return RobotFault(resp.message)
        if resp.refused == "lease":
            return FaceTaken(resp.message)
        return RobotUnavailable(resp.message)

    def start_move(self, values, duration=0.0):
        if self.lost:
            raise FaceTaken("the run lost the face: %s" % self.lost)
        sent = rospy.get_time()
        try:
            resp = self.set_pose(values=bytes(values), duration=duration, lease=self.lease)
        except (rospy.ROSException, rospy.ServiceException) as e:
            if rospy.is_shutdown():
                raise RobotShutdown("shutting down: %s" % e)
            raise RobotUnavailable("robot_bridge did not answer: %s" % e)
        if not resp.success:
            if rospy.is_shutdown():      # the launch is ending: the bridge refuses as its controller goes
                raise RobotShutdown("shutting down: %s" % resp.message)
            raise self._refusal(resp)
        self._pending = (resp.move_id, list(values), sent)

    def _interference(self, s, move_id):
        """The error for a state that shows something this run did not do, or None."""
        if self.lost:
            return FaceTaken("the run lost the face: %s" % self.lost)
        if s.emergency_stop:
            return FaceTaken("the operator stopped the face (emergency neutral): %s" % s.fault)
        if s.fault:
            return RobotFault(s.fault)
        if s.move_id != move_id:
            if s.move_source == EMERGENCY:
                return FaceTaken("the operator took the face back (emergency neutral)")
            return TrialInvalid("the face was moved by %s, not by this run" % (s.move_source or "someone else"))
        return None

    def _wait_arrival(self):
        move_id, values, sent = self._pending
        deadline = rospy.get_time() + self.move_timeout
        with self.cond:
            while True:
                s = self.state
                if s is not None and s.move_id >= move_id:
                    problem = self._interference(s, move_id)
                    if problem is not None:
                        raise problem
                    if s.arrival in ("arrived", "open_loop"):
                        measured = list(bytearray(s.measured)) if s.arrival == "arrived" else None
                        return Arrival(s.header.stamp.to_sec(), measured, rospy.get_time() - sent, s.max_error,
                                       snapshot=(move_id, s.feedback_gaps, s.excursions, s.faults))
                    if s.arrival == "not_reached":
                        raise TrialInvalid("the face did not reach the pose: %s" % describe_off(
                            bytearray(s.off_axes), bytearray(s.target), bytearray(s.measured)))
                    if s.arrival == "no_feedback":
                        raise RobotUnavailable("the controller is not answering: %s" % s.feedback_problem)
                if rospy.is_shutdown():
                    raise RobotShutdown("shutting down")
                if rospy.get_time() > deadline:
                    raise TrialInvalid("the face did not reach the pose within %.1f s (bridge: %s)"
                                       % (self.move_timeout, s.arrival if s is not None else "silent"))
                self.cond.wait(0.02)

    def move(self, values):
        self.start_move(values)
        return self._wait_arrival()

    def wait_idle(self):
        return self._wait_arrival()

    def verify(self, arrival, after=None):
        """The measured pose now, if nothing happened to the face since it arrived;
        judged on a state the bridge published after `after` (the scored frame's stamp)."""
        move_id, gaps, excursions, faults = arrival.snapshot
        deadline = rospy.get_time() + 1.0
        with self.cond:
            while (after is not None and (self.state is None or self.state.header.stamp.to_sec() <= after)
                   and rospy.get_time() < deadline and not rospy.is_shutdown()):
                self.cond.wait(0.02)
            s = self.state
        if after is not None and s.header.stamp.to_sec() <= after:
            raise RobotUnavailable("robot_bridge published no state after the scored frame")
        problem = self._interference(s, move_id)
        if problem is not None:
            raise problem
        if rospy.Time.now() - s.header.stamp > rospy.Duration(2.0):
            raise RobotUnavailable("robot_bridge stopped reporting the actuator state")
        if s.faults != faults:
            raise RobotFault(s.last_error or "a fault came and went during the trial")
        if s.feedback_gaps != gaps:
            raise TrialInvalid("the controller's feedback lapsed during the trial")
        if s.excursions != excursions or s.arrival not in ("arrived", "open_loop"):
            # Back at the pose by now: the bridge's last error says where it went.
            where = (describe_off(bytearray(s.off_axes), bytearray(s.target), bytearray(s.measured)) if s.off_axes
                     else "back since; %s" % (s.last_error or "the bridge counted an excursion"))
            raise TrialInvalid("the face left the pose during the trial (%s: %s)" % (s.arrival, where))
        return list(bytearray(s.measured)) if s.arrival == "arrived" else None

    def wait_fault_cleared(self, should_stop):
        """Until the fault is cleared and the bridge has located the face anew (a face
        still finishing its last step is waited for, up to a move's time; after that
        the next move's refusal says why)."""
        located_by = None
        with self.cond:
            while not should_stop() and not rospy.is_shutdown():
                if self.state is not None and not self.state.fault:
                    located_by = located_by or rospy.get_time() + self.move_timeout
                    if self.state.arrival != "no_feedback" or rospy.get_time() > located_by:
                        return
                self.cond.wait(0.2)


class ScorerClient:
    """Scores camera frames through /borfeo/score; keeps the scored frame."""

    def __init__(self, n_frames=3, timeout=10.0, keep_frames=60):
        self.n_frames = int(n_frames)
        self.timeout = float(timeout)
        self.frames = FrameBuffer(keep_frames, clock=rospy.get_time)
        self.proxy = rospy.ServiceProxy("borfeo/score", ScoreImage, persistent=False)
        self.lock_proxy = rospy.ServiceProxy("borfeo/lock_face_box", LockFaceBox, persistent=False)
        self.locked_box = None          # the face box the scorer holds for this run, if locked
        rospy.Subscriber("camera/image_raw", Image, self.frames.add, queue_size=2, buff_size=2 ** 24)

    def wait_ready(self, timeout=60.0):
        try:
            rospy.wait_for_service(self.proxy.resolved_name, timeout)
        except rospy.ROSException:
            raise ScorerUnavailable("the scorer service %s is not available" % self.proxy.resolved_name)

    def wait_frames(self, n, timeout=5.0):
        """Camera frames arrive, at least `n` within `timeout`; says what was seen."""
        topic = rospy.resolve_name("camera/image_raw")
        fresh = self.frames.wait(n, rospy.get_rostime(), timeout, rospy.is_shutdown)
        if len(fresh) >= n:
            return
        if not fresh:
            raise ScorerUnavailable("pre-flight: no camera frames on %s within %.0f s: is the camera publishing?"
                                    % (topic, timeout))
        raise ScorerUnavailable("pre-flight: only %d frames on %s in %.0f s (%.1f per s); a score averages %d"
                                % (len(fresh), topic, timeout, len(fresh) / timeout, n))

    def frame_at(self, stamp):
        """The scored frame (by stamp); the nearest one if this node missed it."""
        msg = self.frames.nearest(lambda m: abs((m.header.stamp - stamp).to_sec()))
        if msg is None:
            return None
        try:
            return decode_image(msg.encoding, msg.height, msg.width, msg.step, msg.data)
        except ImageDecodeError:
            return None

    def lock_face(self, not_before, keep_box=None):
        """Lock the face box on the neutral frames from `not_before` on, `keep_box` (a box locked before)
        when they agree with it: (box, px it moved since the last lock or None). ScorerUnavailable when
        the scorer refuses (no steady face at neutral) or cannot lock."""
        try:
            rospy.wait_for_service(self.lock_proxy.resolved_name, min(2.0, self.timeout))
            resp = self.lock_proxy(lock=True, n_frames=0, not_before=rospy.Time.from_sec(not_before),
                                   keep_box=list(keep_box or []))
        except (rospy.ROSException, rospy.ServiceException) as e:
            raise ScorerUnavailable("face lock: %s" % e)
        if not resp.success:
            raise ScorerUnavailable("face lock: %s" % resp.message)
        self.locked_box = list(resp.face_box)
        return self.locked_box, (None if resp.moved < 0 else float(resp.moved))

    def release_face_lock(self):
        """The detector on every frame again (the end of a locked run); never raises."""
        if self.locked_box is None:
            return
        self.locked_box = None
        try:
            self.lock_proxy(lock=False, n_frames=0, not_before=rospy.Time(0))
        except (rospy.ROSException, rospy.ServiceException) as e:
            if not rospy.is_shutdown():          # shutting down, the scorer's lock goes with it
                rospy.logwarn("face lock: could not release: %s", e)

    def face_at_neutral(self, not_before):
        """The run loop's look at neutral: locked, the lock is checked anew on
        the neutral frames (the box kept within the detector's jitter, so the run's
        scores stay of one crop; else re-locked, and the shift logged); else one score."""
        if self.locked_box is None:
            return self(not_before).face_found
        try:
            box, moved = self.lock_face(not_before, keep_box=self.locked_box)
        except ScorerUnavailable as e:
            rospy.logwarn("look at neutral: %s", e)
            return False
        if moved:
            rospy.logwarn("look at neutral: the face box moved %.0f px; locked again at %s", moved, box)
        return True

    def score_photo(self, path, timeout=30.0):
        """The seven scores of the image file `path` by this scorer (objective imitate photo:=FILE);
        ValueError when it cannot be read or shows no face, ScorerUnavailable when the scorer does not answer."""
        bgr = cv2.imread(path, cv2.IMREAD_COLOR)
        if bgr is None:
            raise ValueError("not a readable image (PNG, JPEG)")
        try:
            rospy.wait_for_service(self.proxy.resolved_name, timeout)
            resp = self.proxy(ScoreImageRequest(image=bgr_to_image_msg(bgr, rospy.Time.now(), "photo"), n_frames=1))
        except (rospy.ROSException, rospy.ServiceException) as e:
            raise ScorerUnavailable("scoring the photo: %s" % e)
        if not resp.success:
            raise ValueError(resp.message)
        if not resp.scores.face_found:
            raise ValueError("the scorer finds no face in it")
        return [float(v) for v in resp.scores.scores]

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
                     frame_stamp=s.header.stamp.to_sec(),
                     change_from_neutral=resp.change_from_neutral if resp.change_from_neutral >= 0 else None)
