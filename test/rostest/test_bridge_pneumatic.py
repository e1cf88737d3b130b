#!/usr/bin/env python3
"""robot_bridge on the pneumatic face, for real: antagonist hand-overs the muscles
obey, the operator's stop that holds, readings from anyone but the controller, and a
face left by a killed bridge (the controller's watchdog, then a new bridge)."""

import os
import signal
import subprocess
import time
import unittest

import rospy
import rostest
from std_msgs.msg import String
from std_srvs.srv import Trigger

from borfeo.msg import ActuatorState
from borfeo.srv import SetExpression
from borfeo_ros.robot import nikola_protocol
from borfeo_ros.robot.commissioning import load_commissioning
from borfeo_ros.robot.robot_file import load_robot
from rostest_utils import Latest, clear_fault, node_pid

PKG = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
ROBOT = load_robot(os.path.join(PKG, "config", "nikola.yaml"))
COMMISSIONING = load_commissioning(os.path.join(PKG, "config", "commissioning", "sim_nikola.yaml"), ROBOT)
TOLERANCE = [COMMISSIONING.tolerance(a.id, ROBOT.arrival_tolerance[a.id]) for a in ROBOT.axes]


def pose_with(**axes):
    pose = list(ROBOT.neutral)
    for name, v in axes.items():
        pose[int(name[1:]) - 1] = v
    return pose


def readings(msg):
    """rc/return in command units (None for anything but positions)."""
    try:
        values = nikola_protocol.parse_return(msg.data, ROBOT.n_axes).values
    except nikola_protocol.ProtocolError:
        return None
    return None if values is None else COMMISSIONING.to_command_units(values)


def median3(poses):
    """Per axis, the median of three readings: the pose as the bridge reads it (a single
    spike is the potentiometer's, not the muscle's)."""
    return [sorted(column)[1] for column in zip(*poses)]


def near(pose, target):
    return pose is not None and all(abs(p - t) <= tol for p, t, tol in zip(pose, target, TOLERANCE))


class BridgePneumatic(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_bridge_pneumatic")
        cls.state = Latest("/borfeo/actuator_state", ActuatorState)
        cls.feedback = Latest("/rc/return", String)
        rospy.wait_for_service("/borfeo/set_expression", 30)
        cls.set_expression = rospy.ServiceProxy("/borfeo/set_expression", SetExpression)
        cls.clear = rospy.ServiceProxy("/borfeo/clear_fault", Trigger)
        assert cls.state.wait_for(lambda m: m.commissioning and not m.feedback_problem and not m.moving, 30), \
            "the bridge never located the face with its commissioning"

    def measured_now(self):
        """The last three readings' median, in command units."""
        with self.feedback.lock:
            recent = [p for p in (readings(m) for _, m in self.feedback.history[-6:]) if p is not None]
        return median3(recent[-3:]) if len(recent) >= 3 else None

    def go(self, pose, timeout=6.0):
        r = self.set_expression(values=bytes(pose))
        self.assertTrue(r.success, r.message)
        s = self.state.wait_for(lambda m: m.move_id >= r.move_id and m.arrival in ("arrived", "not_reached"), timeout)
        self.assertIsNotNone(s, "the move did not end")
        self.assertEqual(s.arrival, "arrived", s.last_error)
        return s

    def test_1_an_antagonist_hand_over_waits_for_the_measured_release(self):
        self.go(pose_with(x8=255, x12=255, x18=255, x22=255))
        self.feedback.clear()
        self.go(pose_with(x9=255, x13=255, x19=255, x23=255))
        both = []
        with self.feedback.lock:
            poses = [p for p in (readings(m) for _, m in self.feedback.history) if p is not None]
        for k in range(2, len(poses)):
            p = median3(poses[k - 2:k + 1])
            both += [min(p[a - 1], p[b - 1]) for a, b in ROBOT.antagonists]
        # The muscles, measured: never both of a pair above the threshold (plus the readings' noise).
        self.assertLessEqual(max(both), ROBOT.controller.handover_threshold + 5, "both antagonists were active")
        self.go(list(ROBOT.neutral))

    def test_2_the_emergency_stop_holds_until_cleared(self):
        r = self.set_expression(values=bytes(pose_with(x32=100, x10=200, x14=200)))
        self.assertTrue(r.success)
        time.sleep(0.3)
        self.assertTrue(rospy.ServiceProxy("/borfeo/emergency_neutral", Trigger)().success)
        s = self.state.wait_for(lambda m: m.emergency_stop and m.arrival == "arrived", 6)
        self.assertIsNotNone(s, "the face was not brought to neutral and held")
        self.assertTrue(near(self.measured_now(), ROBOT.neutral))
        refused = self.set_expression(name="happiness")
        self.assertFalse(refused.success)
        self.assertEqual(refused.refused, "emergency")
        self.assertTrue(self.clear().success)
        # located: at once where the lag model says; after a reading off it (one of the plant's
        # outliers at the clear) from steady readings, as the clear's reply says
        self.assertIsNotNone(self.state.wait_for(
            lambda m: not m.emergency_stop and not m.fault and not m.feedback_problem, 3))
        self.go(pose_with(x32=60))
        self.go(list(ROBOT.neutral))

    def test_3_readings_from_another_node_are_a_fault(self):
        vals = ",".join(str(v) for v in ROBOT.neutral)
        replay = subprocess.Popen(["rostopic", "pub", "-r", "20", "/rc/return", "std_msgs/String",
                                   "data: '{\"Message\": \"PotentioVals\", \"Vals\": \"%s\"}'" % vals,
                                   "__name:=replay"])
        try:
            s = self.state.wait_for(lambda m: "/replay" in m.fault, 10)
            self.assertIsNotNone(s, "readings from /replay were believed")
            self.assertIn("not believed", s.fault)
            self.assertFalse(self.set_expression(name="happiness").success)
        finally:
            replay.send_signal(signal.SIGINT)
            replay.wait(20)
        clear_fault()
        self.assertIsNotNone(self.state.wait_for(lambda m: not m.fault, 5))

    def test_4_a_face_left_by_a_killed_bridge(self):
        """The controller's watchdog brings it to neutral; a new bridge finds it where it is."""
        posed = pose_with(x32=100, x10=220, x14=220)
        self.go(posed)
        time.sleep(2.5)         # longer than the watchdog: the bridge's keepalive holds the face
        self.assertTrue(near(self.measured_now(), posed), "the face left its pose under a live bridge")
        os.kill(node_pid("/robot_bridge"), signal.SIGKILL)
        killed = time.monotonic()
        self.assertIsNotNone(self.feedback.wait_for(lambda m: near(readings(m), ROBOT.neutral), 10),
                             "the face stayed posed without a bridge")
        back = time.monotonic() - killed
        self.assertGreater(back, 1.0, "back at neutral before the watchdog's 1.5 s")
        # A bridge that starts believes its readings, not neutral: it finds the face at neutral now.
        bridge = subprocess.Popen(["rosrun", "borfeo", "robot_bridge", "__name:=robot_bridge",
                                   "_commissioning:=config/commissioning/sim_nikola.yaml", "_keepalive:=0.5"])
        try:
            self.state.clear()
            s = self.state.wait_for(lambda m: m.commissioning and not m.moving and not m.feedback_problem, 30)
            self.assertIsNotNone(s, "the new bridge did not locate the face")
            self.assertTrue(near(list(bytearray(s.measured)), ROBOT.neutral))
        finally:
            bridge.send_signal(signal.SIGINT)
            bridge.wait(30)


if __name__ == "__main__":
    rostest.rosrun("borfeo", "bridge_pneumatic", BridgePneumatic)
