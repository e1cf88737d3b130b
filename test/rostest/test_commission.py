#!/usr/bin/env python3
"""Commissioning for real: `rosrun borfeo commission` through robot_bridge against the
simulated controller on a plant with known figures (test/fixtures/plants/weak_x14.yaml)
recovers them and names the weak axis; a bridge started on the file it wrote measures
with it."""

import os
import signal
import subprocess
import tempfile
import time
import unittest

import rosgraph
import rospy
import rostest

from borfeo.msg import ActuatorState
from borfeo.srv import SetExpression
from borfeo_ros.robot.commissioning import load_commissioning
from borfeo_ros.robot.robot_file import load_robot
from borfeo_ros.simface.plant import load_plant
from rostest_utils import Latest, node_pid

PKG = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
ROBOT = load_robot(os.path.join(PKG, "config", "nikola.yaml"))
PLANT = load_plant(os.path.join(PKG, "test", "fixtures", "plants", "weak_x14.yaml"), ROBOT)
AXES = (10, 14)


class Commission(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_commission")
        cls.state = Latest("/borfeo/actuator_state", ActuatorState)
        assert cls.state.wait_for(lambda m: not m.feedback_problem, 30), "the bridge never located the face"
        cls.out = os.path.join(rospy.get_param("/borfeo/runs_root"), "commissioning", "weak_x14.yaml")
        if os.path.exists(cls.out):
            os.remove(cls.out)
        run = subprocess.run(["rosrun", "borfeo", "commission", "--axes", ",".join(map(str, AXES)),
                              "--out", cls.out], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                             timeout=240)
        cls.output = run.stdout.decode()
        cls.returncode = run.returncode

    def test_1_it_recovers_the_plant_and_names_the_weak_axis(self):
        self.assertEqual(self.returncode, 0, self.output)
        self.assertIn("x14", self.output)
        c = load_commissioning(self.out, ROBOT)
        self.assertEqual(sorted(c.axes), list(AXES))
        for a in AXES:
            true, got = PLANT.axes[a - 1], c.axes[a]
            # A weak muscle's travel is short: its readings per command unit are gain x strength.
            self.assertAlmostEqual(got.reading_gain / (true.gain * true.strength), 1.0, delta=0.05,
                                   msg="x%d gain %.3f" % (a, got.reading_gain))
            self.assertLessEqual(abs(got.tau - true.tau) / true.tau, 0.2, "x%d tau %.3f" % (a, got.tau))
        self.assertLessEqual(abs(c.axes[10].reading_offset - 12), 3)
        self.assertEqual(c.faulty(), {14: ["weak"]})
        self.assertTrue(os.path.isfile(os.path.splitext(self.out)[0] + ".report.html"), "no report page")

    def test_2_a_bridge_started_on_the_file_measures_with_it(self):
        self.assertEqual(self.returncode, 0, self.output)
        # The commissioning bridge goes first (a second node of the same name would be told to
        # shut down by the master while the first one's shutdown still talks to it).
        os.kill(node_pid("/robot_bridge"), signal.SIGINT)
        deadline = time.monotonic() + 20
        while time.monotonic() < deadline:
            try:
                rosgraph.Master("/test_commission").lookupNode("/robot_bridge")
            except rosgraph.MasterError:
                break
            time.sleep(0.2)
        log = tempfile.TemporaryFile()
        bridge = subprocess.Popen(["rosrun", "borfeo", "robot_bridge", "__name:=robot_bridge",
                                   "_commissioning:=" + self.out], stdout=log, stderr=subprocess.STDOUT)
        try:
            s = self.state.wait_for(lambda m: self.out in m.commissioning and not m.feedback_problem, 30)
            log.seek(0)
            self.assertIsNotNone(s, "the new bridge did not load the commissioning: %s" % log.read().decode())
            pose = list(ROBOT.neutral)
            pose[9] = 200
            r = rospy.ServiceProxy("/borfeo/set_expression", SetExpression)(values=bytes(pose))
            self.assertTrue(r.success, r.message)
            done = self.state.wait_for(lambda m: m.move_id >= r.move_id and m.arrival in ("arrived", "not_reached"),
                                       8)
            self.assertIsNotNone(done)
            # Read on its own scale (0.9 x 200 + 12 = 192), x10 arrives once mapped back.
            self.assertEqual(done.arrival, "arrived", done.last_error)
            self.assertLessEqual(abs(bytearray(done.measured)[9] - 200), 10)
        finally:
            bridge.send_signal(signal.SIGINT)
            bridge.wait(30)


if __name__ == "__main__":
    rostest.rosrun("borfeo", "commission", Commission)
