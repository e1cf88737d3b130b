#!/usr/bin/env python3
"""A run whose camera is covered, one whose scorer dies, then one whose
controller freezes: each ends cleanly, with every trial it paid for on disk."""

import json
import os
import shutil
import signal
import subprocess
import unittest

import actionlib
import rospy
import rostest
from actionlib_msgs.msg import GoalStatus

from borfeo.msg import OptimizeAction, OptimizeGoal, Trial
from rostest_utils import Latest


def trials_of(run_dir):
    with open(os.path.join(run_dir, "trials.jsonl")) as f:
        return [json.loads(line) for line in f]


def start_scorer():
    return subprocess.Popen(["rosrun", "borfeo", "scorer_node", "_n_frames:=2"])


def stop(proc, sig=signal.SIGINT):
    if proc.poll() is None:
        proc.send_signal(sig)
        try:
            proc.wait(20)
        except subprocess.TimeoutExpired:
            proc.kill()


class OptimizeFaults(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_optimize_faults")
        shutil.rmtree(rospy.get_param("~runs_root"), ignore_errors=True)
        cls.client = actionlib.SimpleActionClient("/borfeo/optimize", OptimizeAction)
        assert cls.client.wait_for_server(rospy.Duration(60))
        cls.trials = Latest("/borfeo/trials", Trial)

    def start_run(self, seed, trials_before_fault):
        """A scorer of our own (so it can be killed) and a run that got going."""
        scorer = start_scorer()
        rospy.wait_for_service("/borfeo/score", 60)
        self.trials.clear()
        self.client.send_goal(OptimizeGoal(emotion="sadness", n_trials=40, n_initial=5, seed=seed))
        self.assertIsNotNone(self.trials.wait_for(lambda m: m.index >= trials_before_fault - 1, 90))
        return scorer

    def run_into_fault(self, seed, trials_before_fault, inject, undo=lambda: None):
        """A run that got going, then `inject(scorer)`: it must abort, every trial it
        reported on disk. Returns (result, trials)."""
        scorer = self.start_run(seed, trials_before_fault)
        try:
            inject(scorer)
            self.assertTrue(self.client.wait_for_result(rospy.Duration(120)))
        finally:
            undo()
            stop(scorer)
        self.assertEqual(self.client.get_state(), GoalStatus.ABORTED)
        result = self.client.get_result()
        trials = trials_of(result.run_dir)
        self.assertEqual(len(trials), result.trials_done)
        return result, trials

    def test_0_covered_camera(self):
        """No face at the pose nor at neutral: the setup is at fault, nothing is told."""
        result, trials = self.run_into_fault(
            1, 2, lambda scorer: rospy.set_param("/sim_nikola/lens_cap", True),
            undo=lambda: rospy.set_param("/sim_nikola/lens_cap", False))
        self.assertIn("3 trials in a row failed", result.message)
        last = trials[-3:]
        self.assertTrue(all(t["status"] == "failed" and t["failure_cause"] == "setup" for t in last))
        self.assertTrue(all("no face" in t["failure"] and t["objective"] is None for t in last))
        self.assertTrue(all(t["status"] == "ok" for t in trials[:2]))

    def test_1_scorer_killed_mid_run(self):
        result, trials = self.run_into_fault(2, 3, lambda scorer: stop(scorer, signal.SIGKILL))
        self.assertIn("in a row failed", result.message)
        failed = [t for t in trials if t["status"] == "failed"]
        self.assertEqual(len(failed), 3)
        self.assertTrue(all("scorer unavailable" in t["failure"] for t in failed))
        self.assertTrue(all(t["objective"] is None for t in failed))
        self.assertTrue(all(t["status"] == "ok" for t in trials[:3]))

    def test_2_frozen_controller(self):
        result, trials = self.run_into_fault(3, 2, lambda scorer: rospy.set_param("/sim_nikola/freeze", True))
        self.assertIn("not answering", result.message)
        self.assertTrue(all(t["status"] == "ok" for t in trials))

if __name__ == "__main__":
    rostest.rosrun("borfeo", "optimize_faults", OptimizeFaults)
