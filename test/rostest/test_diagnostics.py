#!/usr/bin/env python3
"""/diagnostics tells the state of each part: OK while the loop works, ERROR
for a controller that stops answering, the run's progress from its trials."""

import unittest

import actionlib
import rospy
import rostest
from actionlib_msgs.msg import GoalStatus
from diagnostic_msgs.msg import DiagnosticStatus

from borfeo.msg import OptimizeAction, OptimizeGoal
from diagnostics_utils import PARTS, DiagnosticsListener, bridge_is_well


class Diagnostics(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_diagnostics")
        cls.diagnostics = DiagnosticsListener()

    def wait_for(self, name, predicate, timeout=20.0):
        return self.diagnostics.wait_for(name, predicate, timeout)

    def test_1_every_part_reports_and_the_loop_is_ok(self):
        for name in PARTS:
            self.assertIsNotNone(self.wait_for(name, lambda s: True), "no status for %s" % name)
        bridge = self.wait_for(PARTS[0], bridge_is_well)
        self.assertTrue(bridge_is_well(bridge), bridge.message)
        self.assertEqual(bridge.hardware_id, "nikola")
        camera = self.wait_for(PARTS[1], lambda s: s.level == DiagnosticStatus.OK)
        self.assertEqual(camera.level, DiagnosticStatus.OK, camera.message)
        self.assertIn("rate (Hz)", [kv.key for kv in camera.values])

    def test_2_a_run_shows_its_progress(self):
        client = actionlib.SimpleActionClient("/borfeo/optimize", OptimizeAction)
        self.assertTrue(client.wait_for_server(rospy.Duration(60)))
        client.send_goal(OptimizeGoal(emotion="happiness", n_trials=3, n_initial=1))
        self.assertTrue(client.wait_for_result(rospy.Duration(120)))
        self.assertEqual(client.get_state(), GoalStatus.SUCCEEDED)
        optimizer = self.wait_for(PARTS[3], lambda s: "trial 3 of 3" in s.message)
        self.assertIn("trial 3 of 3", optimizer.message)
        scorer = self.wait_for(PARTS[2], lambda s: any(kv.key == "latency median (s)" for kv in s.values))
        self.assertEqual(scorer.level, DiagnosticStatus.OK, scorer.message)

    def test_3_a_silent_controller_is_an_error_until_it_answers(self):
        rospy.set_param("/sim_nikola/freeze", True)
        try:
            bridge = self.wait_for(PARTS[0], lambda s: s.level == DiagnosticStatus.ERROR)
            self.assertEqual(bridge.level, DiagnosticStatus.ERROR, bridge.message)
            self.assertIn("rc/return", bridge.message)
        finally:
            rospy.set_param("/sim_nikola/freeze", False)
        bridge = self.wait_for(PARTS[0], bridge_is_well)
        self.assertTrue(bridge_is_well(bridge), bridge.message)


if __name__ == "__main__":
    rostest.rosrun("borfeo", "diagnostics", Diagnostics)
