#!/usr/bin/env python3
"""/borfeo/optimize end to end on the simulated robot: a run, cancel, resume."""

import glob
import json
import os
import shutil
import signal
import subprocess
import time
import unittest

import actionlib
import rospy
import rostest
import yaml
from actionlib_msgs.msg import GoalStatus
from std_msgs.msg import UInt8MultiArray

from borfeo.msg import OptimizeAction, OptimizeGoal, Trial
from borfeo_ros.robot import load_robot
from rostest_utils import Latest

PKG = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
NEUTRAL = load_robot(os.path.join(PKG, "config", "nikola.yaml")).neutral


def trials_of(run_dir):
    with open(os.path.join(run_dir, "trials.jsonl")) as f:
        return [json.loads(line) for line in f]


class OptimizeRuns(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_optimize_action")
        cls.root = rospy.get_param("~runs_root")
        shutil.rmtree(cls.root, ignore_errors=True)
        cls.client = actionlib.SimpleActionClient("/borfeo/optimize", OptimizeAction)
        assert cls.client.wait_for_server(rospy.Duration(60)), "no /borfeo/optimize server"
        cls.trials = Latest("/borfeo/trials", Trial)
        cls.robot = Latest("/sim_nikola/last_command", UInt8MultiArray)

    def run_goal(self, timeout=300, **goal):
        self.client.send_goal(OptimizeGoal(**goal))
        self.assertTrue(self.client.wait_for_result(rospy.Duration(timeout)), "the run did not end")
        return self.client.get_state(), self.client.get_result()

    def test_1_a_short_run_leaves_a_complete_run_directory(self):
        state, result = self.run_goal(emotion="sadness", n_trials=20, n_initial=5, seed=3)
        self.assertEqual(state, GoalStatus.SUCCEEDED, result.message)
        self.assertEqual(result.trials_done, 20)
        run_dir = result.run_dir
        trials = trials_of(run_dir)
        self.assertEqual([t["index"] for t in trials], list(range(20)))
        self.assertEqual(trials[0]["phase"], "seed")
        self.assertEqual([t["phase"] for t in trials[1:6]], ["initial"] * 5)
        for t in trials:
            self.assertEqual(len(t["values"]), 35)
            self.assertEqual(set(t["scores"]), {"anger", "disgust", "fear", "happiness", "sadness",
                                                "surprise", "neutral"})
            self.assertTrue(os.path.getsize(os.path.join(run_dir, t["image"])) > 1000)
            # The scorer says where the scoring time went: waiting for frames, then scoring them.
            tm = t["timings"]
            self.assertTrue(0 < tm["capture"] and 0 < tm["inference"], tm)
            self.assertLessEqual(tm["capture"] + tm["inference"], tm["score"] + 1e-3)
        with open(os.path.join(run_dir, "run.yaml")) as f:
            run = yaml.safe_load(f)
        self.assertEqual(run["emotion"], "sadness")
        self.assertEqual(len(run["robot"]["sha256"]), 64)
        self.assertTrue(run["scorer"]["backend"].startswith("minixception"))
        with open(os.path.join(run_dir, "best.yaml")) as f:
            best = yaml.safe_load(f)
        self.assertAlmostEqual(best["objective"], result.best_objective, places=5)
        self.assertEqual(best["values"], list(bytearray(result.best_values)))
        initial_best = max(t["objective"] for t in trials if t["phase"] == "initial")
        self.assertGreater(result.best_objective, initial_best,
                           "the model phase never beat the initial points")
        self.assertTrue(os.path.exists(os.path.join(run_dir, "summary.md")))
        # The best is now in the expression library.
        with open(os.path.join(self.root, "expressions.yaml")) as f:
            library = yaml.safe_load(f)
        self.assertEqual(library["expressions"]["borfeo_sadness"]["values"], best["values"])
        self.assertIsNotNone(self.robot.wait_for(lambda m: list(bytearray(m.data)) == NEUTRAL, 5))

    def test_2_cancel_ends_cleanly_at_neutral(self):
        self.trials.clear()
        self.client.send_goal(OptimizeGoal(emotion="fear", n_trials=60, n_initial=5, seed=1))
        self.assertIsNotNone(self.trials.wait_for(lambda m: m.index >= 2, 60))
        self.client.cancel_goal()
        self.assertTrue(self.client.wait_for_result(rospy.Duration(60)))
        self.assertEqual(self.client.get_state(), GoalStatus.PREEMPTED)
        result = self.client.get_result()
        trials = trials_of(result.run_dir)           # every line parses: nothing half-written
        self.assertEqual(len(trials), result.trials_done)
        self.assertLess(len(trials), 60)
        self.assertIsNotNone(self.robot.wait_for(lambda m: list(bytearray(m.data)) == NEUTRAL, 5))

    def test_3_resume_after_a_crash_loses_and_repeats_nothing(self):
        victim = subprocess.Popen(["rosrun", "borfeo", "optimizer_node", "__name:=victim", "_emotion:=happiness",
                                   "_n_trials:=40", "_n_initial:=5", "_settle:=0.1", "_n_frames:=2",
                                   "_runs_root:=" + self.root])
        try:
            self.trials.clear()
            got = self.trials.wait_for(lambda m: m.emotion == "happiness" and m.index >= 3, 120)
            self.assertIsNotNone(got, "the victim run never got going")
            victim.send_signal(signal.SIGKILL)
            victim.wait(10)
        finally:
            if victim.poll() is None:
                victim.kill()
        run_dir = max(glob.glob(os.path.join(self.root, "happiness_*")), key=os.path.getmtime)
        before = trials_of(run_dir)
        self.assertGreaterEqual(len(before), 4)
        state, result = self.run_goal(resume_dir=run_dir, n_trials=len(before) + 4)
        self.assertEqual(state, GoalStatus.SUCCEEDED, result.message)
        after = trials_of(run_dir)
        self.assertEqual([t["index"] for t in after], list(range(len(before) + 4)))
        self.assertEqual(after[:len(before)], before)
        self.assertEqual(len({tuple(t["params"]) for t in after}), len(after))


if __name__ == "__main__":
    rostest.rosrun("borfeo", "optimize_action", OptimizeRuns)
