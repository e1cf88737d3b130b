#!/usr/bin/env python3
"""robot_bridge -> sim_nikola -> rc/return -> actuator_state, for real."""

import io
import json
import os
import signal
import subprocess
import time
import unittest

import rosgraph
import rospy
import rostest
from rosgraph_msgs.msg import Log
from std_msgs.msg import String, UInt8MultiArray, UInt32
from std_srvs.srv import Trigger

from borfeo.msg import ActuatorCommand, ActuatorState
from borfeo.srv import FaceLease, SetExpression
from borfeo_ros.robot.expressions import ExpressionLibrary
from borfeo_ros.robot.robot_file import load_robot
from rostest_utils import Latest, clear_fault, wait_for_subscribers

PKG = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
ROBOT = load_robot(os.path.join(PKG, "config", "nikola.yaml"))
LIBRARY = ExpressionLibrary(ROBOT, os.path.join(PKG, "config", "expressions.yaml"))
MARKER_DURATION = 0.4     # s: the valid move sent after a refused command


def values_of(msg):
    return list(bytearray(msg.data if hasattr(msg, "data") else msg.values))


def vals(msg):
    """The values of an rc/command message (Nikola's JSON)."""
    return [int(v) for v in json.loads(msg.data)["Vals"].split(",")]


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
        # The bridge refuses moves until the controller's feedback arrives; on a
        # loaded machine the simulated controller may start after the bridge.
        assert cls.state.wait_for(lambda m: m.feedback_rate > 0 and not m.feedback_problem, 30) is not None, \
            "the bridge never heard the controller's feedback"

    def send(self, values, duration=0.0):
        self.cmd.publish(ActuatorCommand(values=bytes(values), duration=duration, source="test"))

    def arrive(self, values, timeout=10.0):
        return self.state.wait_for(lambda m: m.arrival == "arrived" and list(bytearray(m.target)) == list(values),
                                   timeout)

    def test_1_command_moves_in_steps_and_arrival_is_measured(self):
        target = list(ROBOT.neutral)
        target[9] = target[13] = 200        # inner brows up
        self.rc.clear()
        self.send(target, duration=1.0)
        state = self.arrive(target)
        self.assertIsNotNone(state, "actuator_state never reported the pose as reached")
        steps = [json.loads(m.data) for _, m in self.rc.history]
        rate = ROBOT.controller.output_rate
        self.assertEqual(len(steps), int(round(1.0 * rate)))     # one step per controller tick
        self.assertTrue(all(s["Command"] == "MoveAllAxes" for s in steps))
        firsts = [int(s["Vals"].split(",")[9]) for s in steps]
        self.assertEqual(firsts, sorted(firsts))           # monotone ramp
        self.assertEqual(firsts[-1], 200)
        # Arrived means measured: the stub's potentiometers within tolerance of the target.
        self.assertEqual(state.arrival, "arrived")
        tolerance = ROBOT.arrival_tolerance[10]
        self.assertTrue(all(abs(m - t) <= tolerance for m, t in zip(bytearray(state.measured), target)))
        self.assertEqual(values_of(self.received.msg), target)

    def refused(self, values):
        previous = self.state.wait_for(lambda m: not m.moving, 10)
        self.assertIsNotNone(previous, "the face never came to rest")
        before = self.count.msg.data
        self.rc.clear()
        self.send(values)
        # The structured refusal count, not the wording of last_error.
        state = self.state.wait_for(lambda m: m.refused > previous.refused, 5)
        self.assertIsNotNone(state, "no refusal was reported on actuator_state")
        # Nothing was sent: a valid marker move published after the invalid
        # command reaches rc/command after anything the invalid one could have
        # caused (one publisher, one bridge thread, in order); once the marker
        # has arrived, every step seen and counted must be the marker's.
        marker = list(bytearray(previous.target))
        marker[31] = 30 if marker[31] != 30 else 31        # the jaw: free of the other rules
        self.send(marker, duration=MARKER_DURATION)
        self.assertIsNotNone(self.arrive(marker), "the marker move after a refusal never arrived")
        steps = [vals(m) for _, m in self.rc.history]
        n_marker = int(round(MARKER_DURATION * ROBOT.controller.output_rate))
        self.assertEqual(len(steps), n_marker, "an invalid command reached rc/command")
        # (a move starts from the measured pose: other axes within the arrival tolerance)
        stray = [s for s in steps if any(abs(v - t) > ROBOT.arrival_tolerance[a + 1]
                                         for a, (v, t) in enumerate(zip(s, marker)) if a != 31)]
        self.assertEqual(stray, [], "an invalid command reached rc/command")
        self.assertIsNotNone(self.count.wait_for(lambda m: m.data >= before + n_marker, 5))
        self.assertEqual(self.count.msg.data, before + n_marker)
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
        with self.assertRaises(Exception):  # noqa: B017 (struct.error or genpy's wrapper of it)
            # What publish would do first (a failed publish leaves rospy's topic buffer broken).
            ActuatorCommand(values=over, source="test").serialize(io.BytesIO())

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
        log = Latest("/rosout", Log)
        # connected to every node that logs (the bridge among them) before the junk goes out
        publishers = [p for t, p in rosgraph.Master("/test_bridge_wiring").getSystemState()[0] if t == "/rosout"][0]
        self.assertTrue(any(p.endswith("robot_bridge") for p in publishers), publishers)
        deadline = time.monotonic() + 10
        while log.sub.get_num_connections() < len(publishers) and time.monotonic() < deadline:
            time.sleep(0.05)
        self.assertGreaterEqual(log.sub.get_num_connections(), len(publishers), "not connected to /rosout")
        for payload in ["{", "[]", '{"Message": "PotentioVals", "Vals": "1,2"}', '{"Message": 5}']:
            junk.publish(String(data=payload))
        # The bridge has read the junk when it says so (not after a guessed sleep).
        said = log.seen(lambda m: m.name.endswith("robot_bridge") and "ignoring malformed message" in m.msg, 10)
        log.sub.unregister()
        self.assertIsNotNone(said, "the bridge never read the malformed feedback")
        # A second node publishing on the controller's return topic is itself a fault, named.
        named = self.state.wait_for(lambda m: rospy.get_name() in m.fault and "not believed" in m.fault, 5)
        self.assertIsNotNone(named, "the junk's publisher was not named")
        junk.unregister()
        clear_fault()
        self.assertIsNotNone(self.state.wait_for(lambda m: not m.fault and not m.feedback_problem, 5))
        resp = self.set_expression(name="neutral")
        self.assertTrue(resp.success, resp.message)
        self.assertIsNotNone(self.arrive(list(bytearray(resp.values))), "the bridge stopped measuring arrival")

    def test_7_another_robot_with_another_output(self):
        out = Latest("/tiny/tiny/command", UInt8MultiArray)
        pub = rospy.Publisher("/tiny/borfeo/command", ActuatorCommand, queue_size=5)
        self.assertTrue(wait_for_subscribers(pub))
        target = [10, 10, 200, 0, 0, 90, 128]
        pub.publish(ActuatorCommand(values=bytes(target), source="test"))
        self.assertIsNotNone(out.wait_for(lambda m: list(bytearray(m.data)) == target, 5))
        steps = [list(bytearray(m.data)) for _, m in out.history]
        tiny = load_robot(os.path.join(PKG, "test", "fixtures", "robots", "tiny_face.yaml")).controller
        self.assertEqual(len(steps), int(round(tiny.move_duration * tiny.output_rate)))
        both = [10, 10, 100, 0, 100, 0, 128]            # antagonists 3 and 5 both active
        state = Latest("/tiny/borfeo/actuator_state", ActuatorState)
        pub.publish(ActuatorCommand(values=bytes(both), source="test"))
        self.assertIsNotNone(state.wait_for(lambda m: "x3=100 and x5=100" in m.last_error, 5))

    def test_6_shutdown_returns_to_neutral(self):
        # A second bridge, stopped the way roslaunch stops nodes (SIGINT). It drives a
        # controller of its own (the 7-axis face, open loop): two gates on one
        # controller would be a fault, and this one's feedback would be another face's.
        tiny = load_robot(os.path.join(PKG, "test", "fixtures", "robots", "tiny_face.yaml"))
        out = Latest("/second/tiny/command", UInt8MultiArray)
        proc = subprocess.Popen(["rosrun", "borfeo", "robot_bridge", "__name:=bridge_to_stop", "__ns:=/second",
                                 "_robot_file:=test/fixtures/robots/tiny_face.yaml"])
        try:
            rospy.wait_for_service("/second/borfeo/set_expression", 30)
            smile = [10, 10, 200, 200, 0, 90, 128]
            resp = rospy.ServiceProxy("/second/borfeo/set_expression", SetExpression)(values=bytes(smile))
            self.assertTrue(resp.success, resp.message)
            self.assertIsNotNone(out.wait_for(lambda m: list(bytearray(m.data)) == smile, 10))
            proc.send_signal(signal.SIGINT)
            proc.wait(20)
        finally:
            if proc.poll() is None:
                proc.kill()
        self.assertIsNotNone(out.wait_for(lambda m: list(bytearray(m.data)) == tiny.neutral, 5),
                             "the face did not return to neutral on shutdown")
        steps = [list(bytearray(m.data)) for _, m in out.history]
        back = steps[steps.index(smile):]
        self.assertGreater(len(back), 2, "the way back was a jump, not a ramp")

    # ---- one owner of the face, faults, and the controller's rate --------------
    def test_8_the_lease_holder_alone_moves_the_face_and_the_operator_takes_it_back(self):
        lease = rospy.ServiceProxy("/borfeo/lease", FaceLease)
        taken = lease(holder="test run", ttl=10.0)
        self.assertTrue(taken.success, taken.message)
        try:
            self.assertFalse(lease(holder="second run", ttl=10.0).success)
            busy = self.set_expression(name="happiness")
            self.assertFalse(busy.success)
            self.assertEqual(busy.refused, "lease")
            self.assertIn("in use by test run", busy.message)
            self.assertIsNotNone(self.state.wait_for(lambda m: m.owner == "test run", 5))
            mine = self.set_expression(name="prototype_sadness", lease=taken.lease)
            self.assertTrue(mine.success, mine.message)
            self.assertIsNotNone(self.state.wait_for(lambda m: m.move_id == mine.move_id and m.arrival == "arrived",
                                                     10))
            rospy.ServiceProxy("/borfeo/emergency_neutral", Trigger)()
            back = self.state.wait_for(lambda m: m.move_source == "emergency_neutral" and m.arrival == "arrived", 10)
            self.assertIsNotNone(back, "the emergency neutral did not bring the face back")
            self.assertEqual(back.owner, "")
            self.assertEqual(list(bytearray(back.target)), ROBOT.neutral)
            self.assertFalse(lease(lease=taken.lease, ttl=10.0).success)      # the run cannot renew
            # The stop latches: nothing moves the face until the operator clears it.
            self.assertTrue(back.emergency_stop)
            self.assertEqual(self.set_expression(name="surprise").refused, "emergency")
        finally:
            lease(lease=taken.lease, release=True)
            self.clear_fault()

    def clear_fault(self):
        return rospy.ServiceProxy("/borfeo/clear_fault", Trigger)()

    def test_9_a_controller_error_is_a_fault_until_cleared(self):
        rospy.set_param("/sim_nikola/error", "axis 32 overcurrent")
        try:
            state = self.state.wait_for(lambda m: "overcurrent" in m.fault, 5)
            self.assertIsNotNone(state, "the controller's Error never became a fault")
            refused = self.set_expression(name="surprise")
            self.assertFalse(refused.success)
            self.assertEqual(refused.refused, "fault")
        finally:
            rospy.set_param("/sim_nikola/error", "")
        self.assertTrue(self.clear_fault().success)
        self.assertTrue(self.set_expression(name="neutral").success)

    def test_a_another_publisher_on_the_controller_topic_is_a_fault(self):
        intruder = subprocess.Popen(["rostopic", "pub", "/rc/command", "std_msgs/String", "data: '{}'",
                                     "__name:=intruder"])
        try:
            state = self.state.wait_for(lambda m: "bypassing the safety gate" in m.fault, 15)
            self.assertIsNotNone(state, "a second publisher on rc/command went unnoticed")
            self.assertIn("/intruder", state.fault)
            self.assertFalse(self.clear_fault().success)       # still there
        finally:
            intruder.send_signal(signal.SIGINT)
            intruder.wait(20)
        clear_fault(10.0)
        self.assertIsNotNone(self.state.wait_for(lambda m: m.fault == "", 5))

    def test_b_output_keeps_flowing_under_a_fast_command_stream(self):
        rate = ROBOT.controller.output_rate
        for hz in (50, 200):
            self.rc.clear()
            start = time.monotonic()
            k = 0
            while time.monotonic() - start < 2.0:
                target = list(ROBOT.neutral)
                target[31] = 40 + (k * 13) % 150
                self.send(target, duration=ROBOT.controller.move_duration)
                k += 1
                time.sleep(1.0 / hz)
            end = time.monotonic()
            # The output flowed to the end of the stream (the last command is most often 13
            # units away, one tick: it may go out a tick before the stream's last sleep ends)...
            self.assertIsNotNone(self.rc.seen(lambda m: True, 5))
            self.assertTrue(self.rc.wait_for(lambda m: self.rc.history[-1][0] >= end - 2.0 / rate, 5) is not None,
                            "rc/command stopped before the command stream did")
            # ...and most of the controller's ticks while it flowed carried a
            # step (the stream never starves it): counted over the span the steps
            # arrived in, not over a span of this test's own (loaded) clock.
            with self.rc.lock:
                times = [t for t, _ in self.rc.history]
            sent, span = len(times), times[-1] - times[0]
            self.assertGreater(sent, 0.6 * span * rate, "%d steps in %.2f s at %d Hz of commands (%s)"
                               % (sent, span, hz, self.state.msg.last_error))
            jaw = [vals(m)[31] for _, m in self.rc.history]
            self.assertLessEqual(max(abs(a - b) for a, b in zip(jaw, jaw[1:])),
                                 ROBOT.speed_limits[32] / rate)
        self.set_expression(name="neutral")


if __name__ == "__main__":
    rostest.rosrun("borfeo", "bridge_wiring", BridgeWiring)
