"""robot_bridge: the one way to move the face.

Validates every command against the robot file (nothing unsafe is sent, not
even part of it), plays moves one step per controller tick within the speed
limits, measures arrival from the controller's feedback, holds the face for
one run at a time (/borfeo/lease), watches that nobody else publishes on the
controller's topics (commands, or readings), locates the face from its
readings at start and ramps it to neutral, and returns it to neutral on
shutdown. ~commissioning names the commissioning file (scripts/commission)
that maps the readings to command units and gives the lag model; "auto"
takes <runs_root>/commissioning/<robot>.yaml when there is one. The logic is
borfeo_ros.robot.bridge_core; this node passes topics, services and the time in.

The node's body; nodes/robot_bridge is its entry point.
"""

import os
import threading
import time

import rosgraph
import rospy
from std_msgs.msg import String, UInt8MultiArray
from std_srvs.srv import Trigger, TriggerResponse

from borfeo.msg import ActuatorCommand, ActuatorState
from borfeo.srv import FaceLease, FaceLeaseResponse, SetExpression, SetExpressionResponse
from borfeo_ros.robot import nikola_protocol as proto
from borfeo_ros.robot.bridge_core import BridgeCore
from borfeo_ros.robot.commissioning import CommissioningError, load_commissioning
from borfeo_wiring.params import load_library, load_robot_param, resolve, runs_root

OUTPUTS = {
    "nikola_json": (String, lambda v: String(data=proto.encode_move_all_axes(v))),
    "actuator_command": (ActuatorCommand, lambda v: ActuatorCommand(values=bytes(v), source="robot_bridge")),
    "uint8_multi_array": (UInt8MultiArray, lambda v: UInt8MultiArray(data=bytes(v))),
}


def load_commissioning_param(robot):
    """The commissioning named by ~commissioning: a path, "auto" (the runs root's, if any) or
    "none"; (Commissioning or None, what to log). A named file that does not load ends the node."""
    name = str(rospy.get_param("~commissioning", "auto"))
    if name in ("", "none"):
        return None, "none (~commissioning: none): readings are taken in command units"
    if name == "auto":
        path = os.path.join(runs_root(), "commissioning", robot.name + ".yaml")
        if not os.path.isfile(path):
            return None, ("none found at %s: readings are taken in command units; rosrun borfeo commission "
                          "measures the face" % path)
    else:
        path = resolve(name)
    try:
        c = load_commissioning(path, robot)
    except CommissioningError as e:
        rospy.logfatal("robot_bridge: ~commissioning: %s" % e)
        raise SystemExit(2)
    c.path = path
    faulty = c.faulty()
    return c, "%s of %s%s" % (path, c.date, ("; faulty axes: %s" % faulty) if faulty else "")


def state_msg(s):
    msg = ActuatorState(target=bytes(s.target), measured=bytes(s.measured), moving=s.moving, arrival=s.arrival,
                        off_axes=bytes(s.off_axes), max_error=s.max_error, feedback_age=s.feedback_age,
                        feedback_rate=s.feedback_rate, feedback_problem=s.feedback_problem, move_id=s.move_id,
                        move_source=s.move_source, feedback_gaps=s.feedback_gaps, excursions=s.excursions,
                        faults=s.faults, fault=s.fault,
                        owner=s.owner, last_error=s.last_error, refused=s.refused,
                        following_error=s.following_error, following_share=s.following_share,
                        commissioning=s.commissioning,
                        commissioning_age_days=s.commissioning_age_days, emergency_stop=s.emergency_stop)
    if s.last_error_stamp is not None:
        msg.last_error_stamp = rospy.Time.from_sec(time.time() - (time.monotonic() - s.last_error_stamp))
    return msg


class RobotBridge:
    def __init__(self):
        self.robot = load_robot_param()
        ctl = self.robot.controller
        msg_type, self.encode = OUTPUTS[ctl.protocol]
        library = load_library(self.robot)
        state_rate = rospy.get_param("~state_rate", 10.0)
        self.commissioning, said = load_commissioning_param(self.robot) if ctl.feedback else (None, "")
        try:
            self.core = BridgeCore(
                self.robot, library,
                default_duration=rospy.get_param("~move_duration", 0.0),
                idle_timeout=rospy.get_param("~idle_timeout", 0.0),
                feedback_timeout=rospy.get_param("~feedback_timeout", 0.0),
                lease_ttl=rospy.get_param("~lease_ttl", 5.0), commissioning=self.commissioning,
                on_start=rospy.get_param("~on_start", "neutral"), keepalive=rospy.get_param("~keepalive", 0.0),
                now=time.monotonic(), log_warn=lambda m: rospy.logwarn("robot_bridge: %s" % m))
            if not isinstance(state_rate, (int, float)) or not 0 < state_rate < float("inf"):
                raise ValueError("state_rate must be a number of Hz above 0, not %r" % (state_rate,))
        except ValueError as e:     # BridgeCore's and the rate's messages start with the parameter's name
            rospy.logfatal("robot_bridge: ~%s" % e)
            raise SystemExit(2)
        self.neutral_on_shutdown = rospy.get_param("~neutral_on_shutdown", True)
        node = str(rospy.get_param("~controller_node", "any"))
        self.controller_node = "" if node in ("", "any") else rospy.resolve_name(node)
        self.state_period = 1.0 / float(state_rate)
        self.lock = threading.Lock()
        self.stopping = threading.Event()
        self.worker = None         # the thread that sends steps and states (run)
        self.out = rospy.Publisher(ctl.command_topic, msg_type, queue_size=50)
        self.state_pub = rospy.Publisher("borfeo/actuator_state", ActuatorState, queue_size=10, latch=True)
        rospy.Subscriber("borfeo/command", ActuatorCommand, self.on_command, queue_size=10)
        if ctl.feedback:
            self.return_sub = rospy.Subscriber(ctl.return_topic, String, self.on_return, queue_size=50)
        rospy.Service("borfeo/set_expression", SetExpression, self.on_set_expression)
        rospy.Service("borfeo/lease", FaceLease, self.on_lease)
        rospy.Service("borfeo/emergency_neutral", Trigger, self.on_emergency_neutral)
        rospy.Service("borfeo/clear_fault", Trigger, self.on_clear_fault)
        self.publisher_check = float(rospy.get_param("~publisher_check_period", 1.0))
        if self.publisher_check > 0:
            threading.Thread(target=self.watch_publishers, daemon=True).start()
        rospy.loginfo("robot_bridge: %s, %d axes, output %s on %s at %g Hz, feedback %s", self.robot.name,
                      self.robot.n_axes, ctl.protocol, self.out.resolved_name, ctl.output_rate,
                      rospy.resolve_name(ctl.return_topic) if ctl.feedback else "none (open loop)")
        if ctl.feedback:
            (rospy.loginfo if self.commissioning is not None else rospy.logwarn)(
                "robot_bridge: commissioning: %s", said)
            rospy.loginfo("robot_bridge: on start: locate the face from its readings, then %s",
                          "ramp it to neutral" if self.core.on_start == "neutral" else "hold it where it is")

    # ---- inputs -------------------------------------------------------------
    def on_command(self, msg):
        with self.lock:
            self.core.request(list(bytearray(msg.values)), msg.duration, time.monotonic(), msg.source, msg.lease)
        self.publish_state()

    def on_set_expression(self, req):
        now = time.monotonic()
        with self.lock:
            if req.name:
                r = self.core.request_named(req.name, req.duration, now, "set_expression", req.lease)
            elif len(req.values):
                r = self.core.request(list(bytearray(req.values)), req.duration, now, "set_expression", req.lease)
            else:
                r = None
        if r is None:
            return SetExpressionResponse(success=False, message="give a name or values", refused="unsafe")
        self.publish_state()
        return SetExpressionResponse(success=r.ok, message=r.message, values=bytes(r.values), move_id=r.move_id,
                                     refused=r.reason)

    def on_lease(self, req):
        now = time.monotonic()
        with self.lock:
            if req.release:
                ok, message = self.core.release_face(req.lease, now)
                token = ""
            elif req.lease:
                ok, message = self.core.renew_face(req.lease, req.ttl, now)
                token = req.lease if ok else ""
            else:
                ok, message, token = self.core.take_face(req.holder, req.ttl, now)
                if ok:
                    rospy.loginfo("robot_bridge: the face is held by %s", req.holder)
            holder = self.core.lease.holder if self.core.lease.held(now) else ""
        self.publish_state()
        return FaceLeaseResponse(success=ok, message=message, lease=token, holder=holder)

    def on_emergency_neutral(self, _req):
        with self.lock:
            r = self.core.emergency_neutral(time.monotonic())
        rospy.logwarn("robot_bridge: %s", self.core.last_error)
        self.publish_state()
        return TriggerResponse(success=r.ok, message=r.message)

    def on_clear_fault(self, _req):
        with self.lock:
            ok, message = self.core.clear_fault(time.monotonic())
        rospy.loginfo("robot_bridge: clear_fault: %s", message)
        self.publish_state()
        return TriggerResponse(success=ok, message=message)

    def on_return(self, msg):
        try:
            ret = proto.parse_return(msg.data, self.robot.n_axes)
        except proto.ProtocolError as e:
            with self.lock:
                self.core.on_malformed_feedback(e)
            rospy.logwarn_throttle(5.0, "%s: ignoring malformed message: %s" % (self.return_sub.resolved_name, e))
            return
        with self.lock:
            if ret.values is not None:
                self.core.on_feedback(ret.values, time.monotonic())
            elif ret.kind == "Error":
                self.core.controller_error(ret.error, time.monotonic())
        if ret.kind == "Error":
            rospy.logerr("robot_bridge: controller reports: %s", ret.error)
            self.publish_state()

    def watch_publishers(self):
        """Anyone else publishing on the controller's command topic bypasses the gate;
        anyone but the controller publishing readings is not to be believed."""
        master = rosgraph.Master(rospy.get_name())
        topic, me = self.out.resolved_name, rospy.get_name()
        readings = self.return_sub.resolved_name if self.robot.controller.feedback else None
        while not self.stopping.is_set() and not rospy.is_shutdown():
            try:
                publishers = dict(master.getSystemState()[0])
            except Exception as e:   # the master restarting is not our fault to report
                rospy.logwarn_throttle(30.0, "robot_bridge: cannot ask the master for publishers: %s" % e)
                publishers = None
            if publishers is not None:
                now = time.monotonic()
                with self.lock:
                    known = dict(self.core.foreign_publishers)
                    self.core.set_foreign_publishers([n for n in publishers.get(topic, []) if n != me], now, topic)
                    if readings:
                        self.core.set_feedback_publishers(publishers.get(readings, []), now, self.controller_node,
                                                          readings)
                    changed = self.core.foreign_publishers != known
                if changed:
                    if any(self.core.foreign_publishers.values()):
                        rospy.logerr("robot_bridge: %s", self.core.fault)
                    self.publish_state()
            self.stopping.wait(self.publisher_check)

    # ---- outputs ------------------------------------------------------------
    def publish_state(self, status=None):
        """Publish `status` (the one just computed), or the bridge's status now."""
        if status is None:
            with self.lock:
                status = self.core.status(time.monotonic())
        msg = state_msg(status)
        msg.header.stamp = rospy.Time.now()
        if self.commissioning is not None:
            msg.commissioning_age_days = self.commissioning.age_days(time.time())
        self.state_pub.publish(msg)
        return status

    def step(self):
        with self.lock:
            pose = self.core.tick(time.monotonic())
        if pose is not None:
            self.out.publish(self.encode(pose))

    def run(self):
        next_state, last = 0.0, None
        while not self.stopping.is_set() and not rospy.is_shutdown():
            self.step()
            now = time.monotonic()
            with self.lock:
                s = self.core.status(now)
            # Publish at the state rate, and at once when something a client waits for changes.
            key = (s.arrival, s.move_id, s.fault, s.owner, s.feedback_gaps, s.excursions, s.last_error)
            if key != last or now >= next_state:
                self.publish_state(s)
                next_state, last = now + self.state_period, key
            time.sleep(0.005)

    def on_shutdown(self):
        """Play the move back to neutral to its end before the node exits.

        rospy runs on_shutdown hooks before it closes the publishers. The hook runs
        in the main thread (the signal handler's), never inside the step loop, so
        the lock it takes is not one its own thread holds.
        """
        self.stopping.set()
        if self.worker is not None:
            self.worker.join(2.0)
        if not self.neutral_on_shutdown:
            return
        with self.lock:
            self.core.return_to_neutral(time.monotonic(), "shutdown")
        rospy.loginfo("robot_bridge: returning the face to neutral")
        deadline = time.monotonic() + 10.0
        while self.core.moving and time.monotonic() < deadline:
            self.step()
            time.sleep(0.005)
        self.publish_state()
        time.sleep(0.2)   # let the last messages leave before the publishers close


def main():
    rospy.init_node("robot_bridge")
    bridge = RobotBridge()
    rospy.on_shutdown(bridge.on_shutdown)
    bridge.worker = threading.Thread(target=bridge.run, name="steps", daemon=True)
    bridge.worker.start()
    rospy.spin()
