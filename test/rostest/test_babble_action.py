#!/usr/bin/env python3
"""A babble goal on the simulated robot, then an emotion goal that warm starts from its trials."""

import json
import os
import shutil
import unittest

import rospy
import rostest
import yaml
from actionlib_msgs.msg import GoalStatus

from borfeo.msg import RunState, Trial
from rostest_utils import Latest, optimize_client, run_goal

PROTOTYPES = ["prototype_" + e for e in ("anger", "disgust", "fear", "happiness", "sadness", "surprise")]


def trials_of(run_dir):
    with open(os.path.join(run_dir, "trials.jsonl")) as f:
        return [json.loads(line) for line in f]


def yaml_of(run_dir, name):
    with open(os.path.join(run_dir, name)) as f:
        return yaml.safe_load(f)


class BabbleThenWarmStart(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_babble_action")
        cls.root = rospy.get_param("~runs_root")
        shutil.rmtree(cls.root, ignore_errors=True)
        cls.client = optimize_client()
        cls.trials = Latest("/borfeo/trials", Trial)
        cls.states = Latest("/borfeo/run_state", RunState)

    def run_goal(self, timeout=60, **goal):
        return run_goal(self, self.client, timeout, **goal)

    def test_babble_then_an_emotion_run_from_it(self):
        state, result = self.run_goal(emotion="fear", mode="babble", n_trials=7)
        self.assertEqual(state, GoalStatus.REJECTED)
        self.assertIn("no target emotion", result.message)

        state, result = self.run_goal(mode="babble", n_trials=10, seed=1)
        self.assertEqual(state, GoalStatus.SUCCEEDED, result.message)
        babble_dir = result.run_dir
        self.assertGreater(result.best_objective, 0.0)       # its trial of the highest of the six scores
        self.assertTrue(os.path.basename(babble_dir).startswith("babble_"), babble_dir)
        trials = trials_of(babble_dir)
        self.assertEqual([t.get("seed") for t in trials[:6]], PROTOTYPES)
        # two Sobol poses (the node's babble_space_filling 2), then the search: anger's turn, disgust's
        self.assertEqual([t["phase"] for t in trials[6:]], ["initial", "initial", "model", "model"])
        ok = [t for t in trials if t["status"] == "ok"]
        self.assertGreaterEqual(len(ok), 5, [t.get("failure") for t in trials])
        for t in ok:
            self.assertEqual(t["emotion"], "")
            self.assertEqual(len(t["scores"]), 7)
            self.assertAlmostEqual(t["objective"], max(v for e, v in t["scores"].items() if e != "neutral"))
        self.assertEqual(yaml_of(babble_dir, "run.yaml")["mode"], "babble")
        self.assertFalse(os.path.exists(os.path.join(babble_dir, "best.yaml")))
        reached = yaml_of(babble_dir, "reached.yaml")
        self.assertEqual(set(reached), {"anger", "disgust", "fear", "happiness", "sadness", "surprise", "neutral"})
        outcome = yaml_of(babble_dir, "outcome.yaml")
        self.assertEqual(outcome["outcome"], "done")
        self.assertEqual(outcome["reached"]["fear"]["trial"], reached["fear"]["trial"])
        page = open(os.path.join(babble_dir, "report", os.path.basename(babble_dir) + ".html")).read()
        self.assertIn("What the face reached", page)
        # the console's topics: the trials have no emotion, the run state names the run's kind
        self.assertTrue(any(m.run_dir == babble_dir and m.emotion == "" for _, m in self.trials.history))
        self.assertTrue(any(m.emotion == "babble" and m.state == "done" for _, m in self.states.history))

        state, result = self.run_goal(emotion="fear", n_trials=3, n_initial=1, seed=1)
        self.assertEqual(state, GoalStatus.SUCCEEDED, result.message)
        run = yaml_of(result.run_dir, "run.yaml")
        # its scores are of the babble's crop: the face box the babble locked (today's neutral agrees)
        self.assertEqual(run["face_box_locked"], yaml_of(babble_dir, "run.yaml")["face_box_locked"])
        told = run["prior_trials"]
        self.assertEqual(told["runs"], [{"dir": babble_dir, "used": len(ok), "mode": "babble"}])
        self.assertEqual(told["trials"], len(ok))
        # the default warm start: a self-model of the babble trials is the model's prior mean, and the
        # model guides the trial after the seeds
        self.assertEqual(told["used_as"], "prior_mean")
        fear_trials = trials_of(result.run_dir)
        self.assertEqual(fear_trials[-1]["phase"], "model")
        # after the prototype it films the babble trial that scored fear highest (unless that is the prototype)
        best = max(ok, key=lambda t: t["scores"]["fear"])
        if best.get("seed") == "prototype_fear":
            self.assertEqual([t.get("seed") for t in fear_trials], ["prototype", None, None])
        else:
            self.assertEqual([t.get("seed") for t in fear_trials], ["prototype", "prior_best", None])
            self.assertEqual(fear_trials[1]["params"], best["params"])


if __name__ == "__main__":
    rostest.rosrun("borfeo", "babble_then_warm_start", BabbleThenWarmStart)
