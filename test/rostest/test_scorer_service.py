#!/usr/bin/env python3
"""/borfeo/score on a request image, on camera frames, and with no camera."""

import os
import time
import unittest

import cv2
import rospy
import rostest

from borfeo.msg import EmotionScores
from borfeo.srv import ScoreImage
from borfeo_ros.emotions import EMOTIONS
from borfeo_wiring.images import bgr_to_image_msg
from rostest_utils import Latest

MEDIA = os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))),
                     ".cache", "test_media")


def photo(name):
    img = cv2.imread(os.path.join(MEDIA, name))
    assert img is not None, "missing test photo %s (run tools/setup.sh)" % name
    return bgr_to_image_msg(img, rospy.Time.now())


class ScorerService(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_scorer_service")
        rospy.wait_for_service("/borfeo/score", 60)
        rospy.wait_for_service("/silent/borfeo/score", 60)
        cls.score = rospy.ServiceProxy("/borfeo/score", ScoreImage)
        cls.silent = rospy.ServiceProxy("/silent/borfeo/score", ScoreImage)
        cls.published = Latest("/borfeo/scores", EmotionScores)

    def test_image_in_the_request_is_scored(self):
        resp = self.score(image=photo("0-f15-hao-ph.jpg"))
        self.assertTrue(resp.success, resp.message)
        s = resp.scores
        self.assertEqual(list(s.labels), list(EMOTIONS))
        self.assertTrue(s.face_found)
        self.assertEqual(EMOTIONS[max(range(7), key=lambda i: s.scores[i])], "happiness")
        self.assertAlmostEqual(sum(s.scores), 1.0, places=3)
        self.assertEqual(len(s.face_box), 4)
        self.assertTrue(s.backend.startswith("minixception"))
        self.assertIsNotNone(self.published.wait_for(lambda m: m.face_found, 5))

    def test_the_optimizers_photo_profile_is_the_scorers_answer_and_a_photo_without_a_face_is_refused(self):
        from borfeo_wiring.clients import ScorerClient
        client = ScorerClient()
        profile = client.score_photo(os.path.join(MEDIA, "0-f15-hao-ph.jpg"))
        self.assertEqual(len(profile), 7)
        self.assertEqual(EMOTIONS[max(range(7), key=lambda i: profile[i])], "happiness")
        resp = self.score(image=photo("0-f15-hao-ph.jpg"))
        for got, want in zip(profile, resp.scores.scores):
            self.assertAlmostEqual(got, want, places=5)
        with self.assertRaisesRegex(ValueError, "finds no face"):
            client.score_photo(os.path.join(MEDIA, "free-mountain-vector-01.jpg"))
        with self.assertRaisesRegex(ValueError, "not a readable image"):
            client.score_photo(os.path.abspath(__file__))

    def test_no_face_is_reported_not_an_error(self):
        resp = self.score(image=photo("free-mountain-vector-01.jpg"))
        self.assertTrue(resp.success)
        self.assertFalse(resp.scores.face_found)
        self.assertIn("no face", resp.message)

    def test_bad_image_gets_a_clear_message(self):
        img = photo("single_face.jpg")
        img.step += 7          # step no longer matches the data
        resp = self.score(image=img)
        self.assertFalse(resp.success)
        self.assertIn("bad image", resp.message)
        img = photo("single_face.jpg")
        img.encoding = "yuv422_weird"
        resp = self.score(image=img)
        self.assertFalse(resp.success)
        self.assertIn("encoding", resp.message)

    def test_camera_frames_after_not_before(self):
        not_before = rospy.Time.now() + rospy.Duration(1.0)
        t0 = time.monotonic()
        resp = self.score(n_frames=3, not_before=not_before)
        self.assertTrue(resp.success, resp.message)
        self.assertGreaterEqual(resp.scores.header.stamp, not_before)
        self.assertGreaterEqual(time.monotonic() - t0, 0.9)
        self.assertEqual(resp.scores.n_frames, 3)
        self.assertTrue(resp.scores.face_found)

    def test_silent_camera_times_out(self):
        t0 = time.monotonic()
        resp = self.silent(n_frames=2, not_before=rospy.Time.now())
        self.assertFalse(resp.success)
        self.assertIn("got 0 of 2 frames", resp.message)
        # It gave up after its own frame_timeout (scorer.test), not after a hang.
        timeout = float(rospy.get_param("/silent/scorer_node/frame_timeout"))
        self.assertLess(time.monotonic() - t0, timeout + 4.0)


if __name__ == "__main__":
    rostest.rosrun("borfeo", "scorer_service", ScorerService)
