#!/usr/bin/env python3
"""/borfeo/optimize end to end on the simulated robot: a run, cancel, resume."""

import glob
import json
import os
import shutil
import signal
import subprocess
import tempfile
import time
import unittest

import actionlib
import rospy
import rostest
import yaml
from actionlib_msgs.msg import GoalStatus
from sensor_msgs.msg import Image
from std_msgs.msg import UInt8MultiArray

from borfeo.msg import EmotionScores, OptimizeAction, OptimizeGoal, Trial
from borfeo_ros.robot.robot_file import load_robot
from rostest_utils import Latest, optimize_client, run_goal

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
        cls.client = optimize_client()
        cls.trials = Latest("/borfeo/trials", Trial)
        cls.robot = Latest("/sim_nikola/last_command", UInt8MultiArray)
        cls.scores = Latest("/borfeo/scores", EmotionScores)

    def run_goal(self, timeout=300, **goal):
        return run_goal(self, self.client, timeout, **goal)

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
        self.assertGreater(max(t["objective"] for t in trials if t["phase"] == "model"), initial_best,
                           "the model phase never beat the initial points")
        # The last 3 trials re-filmed the best candidates; best.yaml keeps the
        # best re-filmed one, valued at its re-filmed mean, and says so.
        self.assertEqual([t["phase"] for t in trials[-3:]], ["confirm"] * 3)
        self.assertEqual(best["rule"]["rule"], "confirmed")
        refilmed = [t["objective"] for t in trials[-3:] if t["values"] == best["values"]]
        self.assertAlmostEqual(best["rule"]["refilmed_mean"], sum(refilmed) / len(refilmed), places=6)
        # Nikola's head is fixed: the face box found at neutral was locked for the run,
        # and every score of the run used it.
        box = run["face_box_locked"]
        self.assertEqual(len(box), 4)
        boxes = [list(m.face_box) for _, m in self.scores.history]
        self.assertGreaterEqual(len(boxes), 21)                  # pre-flight + 20 trials
        self.assertEqual(boxes[-20:], [box] * 20)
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
                                   "_n_trials:=8", "_n_initial:=3", "_settle:=0.1", "_n_frames:=2", "_report:=false",
                                   "_prior:=none", "_runs_root:=" + self.root])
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
        # A resume that would change the run is refused before anything moves ...
        state, result = self.run_goal(resume_dir=run_dir, emotion="sadness")
        self.assertEqual(state, GoalStatus.REJECTED)
        self.assertIn("emotion: the run has 'happiness', this launch asks 'sadness'",
                      self.client.get_goal_status_text())
        # ... one without a budget goes on to the run's own 8 trials (the node's default is 100).
        state, result = self.run_goal(resume_dir=run_dir)
        self.assertEqual(state, GoalStatus.SUCCEEDED, result.message)
        after = trials_of(run_dir)
        self.assertEqual([t["index"] for t in after], list(range(8)))
        self.assertEqual(after[:len(before)], before)
        searched = [tuple(t["params"]) for t in after if t["phase"] != "confirm"]
        self.assertEqual(len(set(searched)), len(searched))
        # The confirm phase (the last 3 of 8) re-films poses of the search, nothing new.
        self.assertEqual([t["phase"] for t in after[-3:]], ["confirm"] * 3)
        self.assertTrue(all(tuple(t["params"]) in searched for t in after[-3:]))
        # extend_to lengthens it, on purpose, and run.yaml says so.
        state, result = self.run_goal(resume_dir=run_dir, extend_to=10)
        self.assertEqual(state, GoalStatus.SUCCEEDED, result.message)
        self.assertEqual(len(trials_of(run_dir)), 10)
        with open(os.path.join(run_dir, "run.yaml")) as f:
            self.assertEqual(yaml.safe_load(f)["n_trials"], 10)

    def test_4_bad_goals_are_rejected_before_they_touch_anything(self):
        bad_run = os.path.join(self.root, "not_a_run")
        os.makedirs(bad_run, exist_ok=True)
        with open(os.path.join(bad_run, "run.yaml"), "w") as f:
            f.write("- a\n- list\n")
        outside = tempfile.mkdtemp()
        shutil.copy(os.path.join(bad_run, "run.yaml"), outside)
        for goal, words in [(dict(emotion="sadness", n_trials=0), "n_trials >= 1"),
                            (dict(emotion="", n_trials=5), "no emotion given"),
                            (dict(emotion="joy", n_trials=5), "emotion 'joy' is not one of"),
                            # a goal's own objective reaches the run's checks
                            (dict(objective="mix", n_trials=5), "objective mix needs mix"),
                            (dict(objective="imitate", profile="0,0,0,1,0,0,0", emotion="fear", n_trials=5),
                             "the run's emotion is the profile's highest-scoring happiness"),
                            (dict(resume_dir=bad_run), "expected a mapping of settings, got list"),
                            (dict(resume_dir=outside), "is not under the runs root")]:
            state, _ = self.run_goal(timeout=10, **goal)
            self.assertEqual(state, GoalStatus.REJECTED, goal)
            self.assertIn(words, self.client.get_goal_status_text())
        self.assertEqual(self.run_goal(emotion="Sadness", n_trials=2, n_initial=1)[0], GoalStatus.SUCCEEDED)

    def test_5_a_goal_during_a_run_is_refused_unless_it_asks_to_preempt(self):
        other = actionlib.SimpleActionClient("/borfeo/optimize", OptimizeAction)
        self.assertTrue(other.wait_for_server(rospy.Duration(10)))
        self.trials.clear()
        self.client.send_goal(OptimizeGoal(emotion="fear", n_trials=30, n_initial=3, seed=4))
        self.assertIsNotNone(self.trials.wait_for(lambda m: m.emotion == "fear" and m.index >= 1, 60))
        for goal in (OptimizeGoal(emotion="", n_trials=5), OptimizeGoal(emotion="surprise", n_trials=5)):
            other.send_goal(goal)
            self.assertTrue(other.wait_for_result(rospy.Duration(10)))
            self.assertEqual(other.get_state(), GoalStatus.REJECTED)
        self.assertEqual(self.client.get_state(), GoalStatus.ACTIVE, "a refused goal cancelled the run")
        other.send_goal(OptimizeGoal(emotion="surprise", n_trials=2, n_initial=1, preempt=True))
        self.assertTrue(self.client.wait_for_result(rospy.Duration(60)))
        self.assertEqual(self.client.get_state(), GoalStatus.PREEMPTED)
        self.assertTrue(other.wait_for_result(rospy.Duration(120)))
        self.assertEqual(other.get_state(), GoalStatus.SUCCEEDED)

    def test_6_the_library_changes_only_when_a_run_earns_it(self):
        path = os.path.join(self.root, "expressions.yaml")
        with open(path) as f:
            before = yaml.safe_load(f)["expressions"]
        # test_2's cancelled run, test_4's and test_5's 2-trial runs: none beat test_1's sadness.
        self.assertIn("borfeo_sadness", before)
        self.assertIn("sadness_", before["borfeo_sadness"]["run_dir"])
        for _name, entry in before.items():
            self.assertNotIn("fear_", entry["run_dir"], "a cancelled run changed the library")
        # An earlier run that found an excellent face (its score raised by hand): a 2-trial run,
        # which re-films it as a seed and whose model never guides a trial, must not replace it,
        # whatever the camera's noise.
        with open(path) as f:
            data = yaml.safe_load(f)
        data["expressions"]["borfeo_sadness"]["objective"] = 0.99
        with open(path, "w") as f:
            yaml.safe_dump(data, f)
        before = data["expressions"]
        state, result = self.run_goal(emotion="sadness", n_trials=2, n_initial=1, seed=9)
        self.assertEqual(state, GoalStatus.SUCCEEDED, result.message)
        with open(path) as f:
            after = yaml.safe_load(f)
        self.assertEqual(after["expressions"]["borfeo_sadness"], before["borfeo_sadness"])
        with open(os.path.join(result.run_dir, "outcome.yaml")) as f:
            outcome = yaml.safe_load(f)
        self.assertEqual((outcome["outcome"], outcome["exit_status"]), ("done", 0))
        self.assertEqual(outcome["library"]["saved"], [])
        self.assertIn("the model proposed none of the run's trials", outcome["library"]["why"])

    def test_7_preflight_finds_a_camera_without_a_face_in_seconds(self):
        rospy.set_param("/sim_nikola/lens_cap", True)
        # The simulated camera looks at ~lens_cap twice a second: the goal goes once it films
        # darkness, or the pre-flight's neutral frames may be half lit (no lock, not no face).
        frames = Latest("/camera/image_raw", Image)
        dark = frames.wait_for(lambda m: m.data and sum(bytearray(m.data[::997])) / len(m.data[::997]) < 40, 10)
        frames.sub.unregister()
        self.assertIsNotNone(dark, "the lens cap never darkened the camera")
        try:
            start = time.monotonic()
            state, result = self.run_goal(timeout=60, emotion="anger", n_trials=5)
        finally:
            rospy.set_param("/sim_nikola/lens_cap", False)
        self.assertEqual(state, GoalStatus.ABORTED)
        self.assertIn("pre-flight: the scorer finds no face at neutral", result.message)
        self.assertLess(time.monotonic() - start, 30)
        self.assertFalse(glob.glob(os.path.join(self.root, "anger_*")), "a refused run left a folder")

    def test_8_a_one_run_node_writes_its_report_and_exits_with_the_outcome(self):
        proc = subprocess.run(["rosrun", "borfeo", "optimizer_node", "__name:=oneshot", "_emotion:=Surprise",
                               "_n_trials:=3", "_n_initial:=1", "_settle:=0.1", "_n_frames:=2", "_prior:=none",
                               "_runs_root:=" + self.root], timeout=300)
        self.assertEqual(proc.returncode, 0)
        run_dir = max(glob.glob(os.path.join(self.root, "surprise_*")), key=os.path.getmtime)
        with open(os.path.join(run_dir, "outcome.yaml")) as f:
            outcome = yaml.safe_load(f)
        self.assertEqual(outcome["outcome"], "done")
        self.assertTrue(os.path.isfile(os.path.join(run_dir, "report", "index.html")), outcome)
        self.assertEqual(outcome["report"], os.path.join(run_dir, "report", "index.html"))
        bad = subprocess.run(["rosrun", "borfeo", "optimizer_node", "__name:=oneshot", "_emotion:=joy",
                              "_runs_root:=" + self.root], timeout=60)
        self.assertEqual(bad.returncode, 2)

    def test_9_a_warm_start_tells_earlier_runs_first_and_refuses_a_run_that_does_not_match(self):
        earlier = sorted(glob.glob(os.path.join(self.root, "sadness_*")), key=os.path.getmtime)[0]   # test_1's
        n_ok = sum(t["status"] == "ok" for t in trials_of(earlier))
        before = set(glob.glob(os.path.join(self.root, "*_*")))
        fear = sorted(glob.glob(os.path.join(self.root, "fear_*")))[0]
        # Another emotion's run is usable (every trial teaches every emotion); a run of another space,
        # named: refused before anything moves, no run directory.
        other = os.path.join(tempfile.mkdtemp(prefix="borfeo_other_space_"), "fear_run")
        shutil.copytree(fear, other)
        with open(os.path.join(other, "run.yaml")) as f:
            stored = yaml.safe_load(f)
        stored["space"] = "asymmetric" if stored.get("space") != "asymmetric" else "symmetric"
        with open(os.path.join(other, "run.yaml"), "w") as f:
            yaml.safe_dump(stored, f)
        bad = subprocess.run(["rosrun", "borfeo", "optimizer_node", "__name:=warm", "_emotion:=sadness",
                              "_prior:=" + other, "_runs_root:=" + self.root], timeout=60,
                             stderr=subprocess.PIPE, stdout=subprocess.PIPE)
        shutil.rmtree(os.path.dirname(other), ignore_errors=True)
        self.assertEqual(bad.returncode, 2)
        self.assertIn(b"space: that run has '%s'" % stored["space"].encode(), bad.stdout + bad.stderr)
        self.assertEqual(set(glob.glob(os.path.join(self.root, "*_*"))), before)
        proc = subprocess.run(["rosrun", "borfeo", "optimizer_node", "__name:=warm", "_emotion:=sadness",
                               "_n_trials:=3", "_n_initial:=2", "_settle:=0.1", "_n_frames:=2", "_report:=false",
                               "_save:=never", "_prior:=" + earlier, "_runs_root:=" + self.root], timeout=300)
        self.assertEqual(proc.returncode, 0)
        run_dir = max(glob.glob(os.path.join(self.root, "sadness_*")), key=os.path.getmtime)
        with open(os.path.join(run_dir, "run.yaml")) as f:
            run = yaml.safe_load(f)
        self.assertEqual(run["prior"], earlier)
        self.assertEqual(run["prior_trials"]["runs"][0]["dir"], earlier)
        self.assertEqual(run["prior_trials"]["trials"], n_ok)
        # With the earlier trials told, the model guides from the first new trial
        # (the prototype seed aside): neither of the 2 space-filling trials is spent.
        self.assertNotIn("initial", [t["phase"] for t in trials_of(run_dir)])


if __name__ == "__main__":
    rostest.rosrun("borfeo", "optimize_action", OptimizeRuns)
