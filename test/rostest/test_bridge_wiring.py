#!/usr/bin/env python3
"""robot_bridge -> sim_nikola -> rc/return -> actuator_state, for real."""

import json
import os
import signal
import subprocess
import time
import unittest

import rospy
import rostest
from std_msgs.msg import String, UInt8MultiArray, UInt32

from borfeo.msg import ActuatorCommand, ActuatorState
from borfeo.srv import SetExpression
from borfeo_ros.expressions import ExpressionLibrary
from borfeo_ros.robot import load_robot
from rostest_utils import Latest, wait_for_subscribers

PKG = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
ROBOT = load_robot(os.path.join(PKG, "config", "nikola.yaml"))
LIBRARY = ExpressionLibrary(ROBOT, os.path.join(PKG, "config", "expressions.yaml"))


def values_of(msg):
    return list(bytearray(msg.data if hasattr(msg, "data") else msg.values))


class BridgeWiring(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_bridge_wiring")
        cls.cmd = rospy.Publisher("/borfeo/command", ActuatorCommand, queue_size=10)
        cls.state = Latest("/borfeo/actuator_state", ActuatorState)
        cls.rc = Latest("/rc/command", String)
        cls.received = Latest("/sim_nikola/last_command", UInt8MultiArray)
        cls.count = Latest("/sim_nikola/command_count", UInt32)
        rospy.wait_for_service("/borfeo/set_expression", 30)
        cls.set_expression = rospy.ServiceProxy("/borfeo/set_expression", SetExpression)
        assert wait_for_subscribers(cls.cmd)
        assert cls.count.wait_for(lambda m: True, 10) is not None

    def send(self, values, duration=0.0):
        self.cmd.publish(ActuatorCommand(values=bytes(values), duration=duration, source="test"))

    def arrive(self, values, timeout=10.0):
        return self.state.wait_for(lambda m: not m.moving and list(bytearray(m.target)) == list(values), timeout)

    def test_1_command_moves_in_steps_and_feedback_arrives(self):
        target = list(ROBOT.neutral)
        target[9] = target[13] = 200        # inner brows up
        self.rc.clear()
        self.send(target, duration=1.0)
        state = self.arrive(target)
        self.assertIsNotNone(state, "actuator_state never reported the pose as reached")
        steps = [(t, json.loads(m.data)) for t, m in self.rc.history]
        self.assertEqual(len(steps), 20)
        self.assertTrue(all(s["Command"] == "MoveAllAxes" for _, s in steps))
        span = steps[-1][0] - steps[0][0]
        self.assertAlmostEqual(span, 1.0 * 19 / 20, delta=0.25)
        firsts = [int(s["Vals"].split(",")[9]) for _, s in steps]
        self.assertEqual(firsts, sorted(firsts))           # monotone ramp
        self.assertEqual(firsts[-1], 200)
        # Potentiometer feedback from the stub reaches actuator_state.
        fed = self.state.wait_for(lambda m: len(m.measured) == 35 and abs(bytearray(m.measured)[9] - 200) <= 3, 5)
        self.assertIsNotNone(fed, "measured values never followed the target")
        self.assertEqual(values_of(self.received.msg), target)

    def refused(self, values):
        before = self.count.msg.data
        previous = self.state.msg.last_error if self.state.msg else ""
        self.rc.clear()
        self.send(values)
        state = self.state.wait_for(lambda m: "refused" in m.last_error and m.last_error != previous, 5)
        self.assertIsNotNone(state, "no refusal was reported on actuator_state")
        time.sleep(0.5)
        self.assertEqual(self.rc.history, [], "an invalid command reached rc/command")
        self.assertEqual(self.count.msg.data, before)
        return state.last_error

    def test_2_invalid_commands_never_reach_the_robot(self):
        self.assertIn("expected 35 values", self.refused([0] * 34))
        both = list(ROBOT.neutral)
        both[7] = both[8] = 100
        self.assertIn("x8=100 and x9=100 are antagonists", self.refused(both))
        lids = list(ROBOT.neutral)
        lids[0], lids[5] = 250, 100
        self.assertIn("x1 + x6 <= 300", self.refused(lids))
        # 300 cannot even be put in a message: uint8 serialization refuses it.
        over = list(ROBOT.neutral)
        over[3] = 300
        with self.assertRaises(Exception):
            self.cmd.publish(ActuatorCommand(values=over, source="test"))

    def test_3_set_expression_by_name_reaches_the_stub(self):
        resp = self.set_expression(name="happiness")
        self.assertTrue(resp.success, resp.message)
        expected = LIBRARY.get("prototype_happiness")
        self.assertEqual(list(bytearray(resp.values)), expected)
        self.assertIsNotNone(self.arrive(expected))
        self.assertIsNotNone(self.received.wait_for(lambda m: values_of(m) == expected, 5))

    def test_4_unknown_name_fails_and_lists_names(self):
        resp = self.set_expression(name="joy")
        self.assertFalse(resp.success)
        self.assertIn("unknown expression 'joy'", resp.message)
        self.assertIn("prototype_sadness", resp.message)

    def test_5_malformed_feedback_does_not_crash_the_bridge(self):
        junk = rospy.Publisher("/rc/return", String, queue_size=10)
        wait_for_subscribers(junk)
        for payload in ["{", "[]", '{"Message": "PotentioVals", "Vals": "1,2"}', '{"Message": 5}']:
            junk.publish(String(data=payload))
        time.sleep(0.5)
        resp = self.set_expression(name="neutral")
        self.assertTrue(resp.success, resp.message)

    def test_7_another_robot_with_another_output(self):
        out = Latest("/tiny/tiny/command", UInt8MultiArray)
        pub = rospy.Publisher("/tiny/borfeo/command", ActuatorCommand, queue_size=5)
        self.assertTrue(wait_for_subscribers(pub))
        target = [10, 10, 200, 0, 0, 90, 128]
        pub.publish(ActuatorCommand(values=bytes(target), source="test"))
        self.assertIsNotNone(out.wait_for(lambda m: list(bytearray(m.data)) == target, 5))
        steps = [list(bytearray(m.data)) for _, m in out.history]
        self.assertEqual(len(steps), 6)                 # tiny_face.yaml: move_steps 6
        both = [10, 10, 100, 0, 100, 0, 128]            # antagonists 3 and 5 both active
        state = Latest("/tiny/borfeo/actuator_state", ActuatorState)
        pub.publish(ActuatorCommand(values=bytes(both), source="test"))
        self.assertIsNotNone(state.wait_for(lambda m: "x3=100 and x5=100" in m.last_error, 5))

    def test_6_shutdown_returns_to_neutral(self):
        # A second bridge, stopped the way roslaunch stops nodes (SIGINT).
        proc = subprocess.Popen(["rosrun", "borfeo", "robot_bridge", "__name:=bridge_to_stop",
                                 "/borfeo/set_expression:=/second/set_expression",
                                 "/borfeo/command:=/second/command",
                                 "/borfeo/actuator_state:=/second/actuator_state"])
        try:
            rospy.wait_for_service("/second/set_expression", 30)
            surprise = LIBRARY.get("prototype_surprise")
            resp = rospy.ServiceProxy("/second/set_expression", SetExpression)(name="prototype_surprise")
            self.assertTrue(resp.success, resp.message)
            self.assertIsNotNone(self.received.wait_for(lambda m: values_of(m) == surprise, 10))
            proc.send_signal(signal.SIGINT)
            proc.wait(20)
        finally:
            if proc.poll() is None:
                proc.kill()
        self.assertIsNotNone(self.received.wait_for(lambda m: values_of(m) == ROBOT.neutral, 5),
                             "the face did not return to neutral on shutdown")


if __name__ == "__main__":
    rostest.rosrun("borfeo", "bridge_wiring", BridgeWiring)
