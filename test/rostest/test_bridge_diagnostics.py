#!/usr/bin/env python3
"""bridge.launch, no optimizer, no camera: /diagnostics carries the bridge's
status from one health_monitor, and the parts that are not in the launch
(camera, scorer, optimizer) say so without an error; an emergency stop is an
error until it is cleared."""

import unittest

import rosgraph
import rospy
import rostest
from diagnostic_msgs.msg import DiagnosticStatus
from std_srvs.srv import Trigger

from borfeo.msg import ActuatorState
from borfeo.srv import SetExpression
from diagnostics_utils import BRIDGE, CAMERA, OPTIMIZER, PARTS, SCORER, DiagnosticsListener, bridge_is_well, value
from rostest_utils import Latest


class BridgeDiagnostics(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_bridge_diagnostics")
        cls.diagnostics = DiagnosticsListener()

    def test_1_the_bridge_reports_and_the_absent_parts_are_not_errors(self):
        for name in PARTS:
            self.assertIsNotNone(self.diagnostics.wait_for(name, lambda s: True, 30.0), "no status for %s" % name)
        bridge = self.diagnostics.wait_for(BRIDGE, bridge_is_well)
        self.assertTrue(bridge_is_well(bridge), bridge.message)
        self.assertEqual(bridge.hardware_id, "nikola")
        for key in ("following error (units)", "commissioning", "emergency stop"):
            self.assertIsNotNone(value(bridge, key), "no %r in %s" % (key, bridge.values))
        for name, words in ((CAMERA, "no camera in this launch"), (SCORER, "no scoring yet"), (OPTIMIZER, "no run")):
            status = self.diagnostics.latest[name]
            self.assertEqual(status.level, DiagnosticStatus.OK, "%s: %s" % (name, status.message))
            self.assertIn(words, status.message)

    def test_2_one_health_monitor(self):
        """bridge.launch starts it once: two would publish each status twice."""
        publishers = dict(rosgraph.Master("/test_bridge_diagnostics").getSystemState()[0]).get("/diagnostics", [])
        self.assertEqual(publishers, ["/health_monitor"])

    def test_3_a_face_moved_by_a_lab_node_keeps_the_bridge_well(self):
        states = Latest("/borfeo/actuator_state", ActuatorState)
        rospy.wait_for_service("/borfeo/set_expression", 30)
        resp = rospy.ServiceProxy("/borfeo/set_expression", SetExpression)(name="happiness")
        self.assertTrue(resp.success, resp.message)
        arrived = states.wait_for(lambda m: m.move_id == resp.move_id and m.arrival == "arrived", 15.0)
        self.assertIsNotNone(arrived, "the face never arrived: %s" % (states.msg,))
        self.diagnostics.forget(BRIDGE)            # a status judged after the move
        bridge = self.diagnostics.wait_for(BRIDGE, lambda s: value(s, "arrival") == "arrived" and bridge_is_well(s))
        self.assertEqual(value(bridge, "arrival"), "arrived", bridge.message)
        self.assertTrue(bridge_is_well(bridge), bridge.message)

    def test_4_an_emergency_stop_is_an_error_until_cleared(self):
        for service in ("/borfeo/emergency_neutral", "/borfeo/clear_fault"):
            rospy.wait_for_service(service, 30)
        self.assertTrue(rospy.ServiceProxy("/borfeo/emergency_neutral", Trigger)().success)
        bridge = self.diagnostics.wait_for(BRIDGE, lambda s: s.level == DiagnosticStatus.ERROR)
        self.assertEqual(bridge.level, DiagnosticStatus.ERROR, bridge.message)
        self.assertIn("emergency stop latched: clear with rosservice call /borfeo/clear_fault", bridge.message)
        self.assertEqual(value(bridge, "emergency stop"), "latched")
        self.assertTrue(rospy.ServiceProxy("/borfeo/clear_fault", Trigger)().success)
        bridge = self.diagnostics.wait_for(BRIDGE, bridge_is_well)
        self.assertTrue(bridge_is_well(bridge), bridge.message)


if __name__ == "__main__":
    rostest.rosrun("borfeo", "bridge_diagnostics", BridgeDiagnostics)
