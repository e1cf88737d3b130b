"""objective preference: scripted raters choose between two faces through the console's JSON API.

A test case of web_human.test (test_web_human.py runs it beside the rated run:
one launch, one simulated face for both). The optimizer and console of the
namespace pref run on the simulated Nikola with min_raters 2 and rating_timeout 4. Each trial after the
first is shown beside an earlier one; R1 and R2 answer by the scorer's score
of the target emotion (the face holds the new pose while its pair waits; the
earlier trial's score is in the console's trial list), as a person would by
eye. Around them the API refuses what it must (a malformed answer, another
pair, a duplicate from a reload, a closed pair), and on one trial R2 has left:
the pair times out, the trial fails with failure_cause rating, and the run
goes on. At the end trials.jsonl holds exactly the answers that were counted.
"""

import json
import os
import time
import unittest
import urllib.error
import urllib.request

import rospy
from actionlib_msgs.msg import GoalStatus

from borfeo.msg import OptimizeGoal
from rostest_utils import optimize_client
from web_helpers import call_json, console_url

NODE = "/pref/web_node"
N_TRIALS = 4
EMOTION = "happiness"
R2_AWAY = 2                 # the trial whose pair only R1 answers
TIE_BAND = {"R1": 0.02, "R2": 0.10}


def api(path, body=None):
    return call_json(path, body, node=NODE)


def choose(rater, new_score, other_score):
    """What a rater who sees the scorer's scores answers: the face that scores higher, or a tie."""
    if abs(new_score - other_score) <= TIE_BAND[rater]:
        return "tie"
    return "trial" if new_score > other_score else "other"


class PreferenceObjective(unittest.TestCase):
    """Needs a node (rospy.init_node) and web_human.test's graph."""

    def wait_pair(self, k, timeout=90.0):
        """The console's state once trial k's pair awaits answers."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            state = api("/api/state")[1]
            if state["comparison"] and state["comparison"]["trial"] == k:
                return state
            time.sleep(0.1)
        self.fail("trial %d's pair never awaited answers; the console shows %s" % (k, state["comparison"]))

    def refused_answer(self, body, status, code):
        got_status, reply = api("/api/comparisons", body)
        self.assertEqual((got_status, reply.get("code")), (status, code), (body, reply))
        self.assertTrue(reply["error"])
        return reply["error"]

    def answer(self, k, other, rater, choice):
        status, reply = api("/api/comparisons", {"trial": k, "other": other, "rater": rater, "choice": choice})
        self.assertEqual(status, 201, reply)
        return (k, other, rater, choice)

    def test_a_compared_run(self):
        client = optimize_client("/pref/borfeo/optimize")
        self.refused_answer({"trial": 1, "other": 0, "rater": "R1", "choice": "tie"}, 409, "not_awaiting")
        client.send_goal(OptimizeGoal(emotion=EMOTION, n_trials=N_TRIALS, n_initial=2, seed=3))
        counted = {}
        for k in range(1, N_TRIALS):
            state = self.wait_pair(k)
            pair = state["comparison"]
            other = pair["other"]
            self.assertEqual((pair["emotion"], pair["min_raters"], pair["raters"], pair["needed"]),
                             (EMOTION, 2, [], 2))
            self.assertLess(other, k)
            self.assertIsNotNone(pair["remaining_s"])
            # Both photos are served, the new trial's before it is written.
            for url in pair["images"]:
                status, _ = call_image(url)
                self.assertEqual(status, 200, url)
            earlier = {t["index"]: t for t in state["trials"]}[other]
            new_score = state["scores"]["scores"][EMOTION]
            if k == 1:
                good = {"trial": k, "other": other, "rater": "R9", "choice": "tie"}
                bad = [({"choice": "left"}, 400, "bad_choice"), ({"rater": "R 9"}, 400, "bad_rater"),
                       ({"x": 1}, 400, "bad_request"), ({"other": str(other)}, 400, "bad_request"),
                       ({"trial": k + 1}, 409, "wrong_pair")]
                for change, status, code in bad:
                    self.refused_answer(dict(good, **change), status, code)
            entries = [self.answer(k, other, "R1", choose("R1", new_score, earlier["scores"][EMOTION]))]
            # R1 reloads the page and answers again: refused, counted once.
            self.refused_answer({"trial": k, "other": other, "rater": "R1", "choice": "tie"}, 409, "duplicate")
            if k != R2_AWAY:
                entries.append(self.answer(k, other, "R2", choose("R2", new_score, earlier["scores"][EMOTION])))
                self.refused_answer({"trial": k, "other": other, "rater": "R3", "choice": "tie"}, 409, "late")
            counted[k] = (other, entries)
        self.assertTrue(client.wait_for_result(rospy.Duration(120)), "the run did not end")
        self.assertEqual(client.get_state(), GoalStatus.SUCCEEDED, client.get_result().message)
        self.refused_answer({"trial": N_TRIALS, "other": 0, "rater": "R1", "choice": "tie"}, 409, "not_awaiting")
        with open(os.path.join(client.get_result().run_dir, "trials.jsonl")) as f:
            trials = [json.loads(line) for line in f]
        self.assertEqual([t["index"] for t in trials], list(range(N_TRIALS)))
        self.assertEqual((trials[0]["partner"], trials[0]["comparisons"]), (None, []))
        for k in range(1, N_TRIALS):
            t, (other, entries) = trials[k], counted[k]
            self.assertEqual(t["partner"], other)
            self.assertEqual([(c["trial"], c["other"], c["rater"], c["choice"]) for c in t["comparisons"]], entries)
            if k == R2_AWAY:
                self.assertEqual((t["status"], t["failure_cause"]), ("failed", "rating"), t.get("failure"))
                self.assertTrue(os.path.isfile(os.path.join(client.get_result().run_dir, t["image"])), t["image"])
            else:
                self.assertEqual(t["status"], "ok", t.get("failure"))
        # The console shows the same trials and answers.
        shown = api("/api/state")[1]["trials"]
        self.assertEqual([(s["index"], s.get("status", "ok")) for s in shown],
                         [(t["index"], t["status"]) for t in trials])
        self.assertEqual([len(s.get("comparisons") or []) for s in shown], [len(t["comparisons"]) for t in trials])


def call_image(url):
    """(status, bytes) of an image the console serves."""
    try:
        with urllib.request.urlopen(console_url(url, node=NODE), timeout=10) as r:
            return r.status, r.read()
    except urllib.error.HTTPError as e:
        return e.code, e.read()
