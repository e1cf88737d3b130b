#!/usr/bin/env python3
"""camera_node's camera/image_raw/compressed: JPEG frames that decode to the raw frames of the same stamp,
at the ~jpeg_quality asked for."""

import time
import unittest

import cv2
import numpy as np
import rospy
import rostest
from sensor_msgs.msg import CompressedImage, Image

from rostest_utils import Latest

# camera.test: the calibrated camera asks for this quality, the uncalibrated one keeps the default (80).
LOW_QUALITY = 20


def pairs(raw, jpeg, want=3, timeout=20.0):
    """[(raw Image, CompressedImage)] of frames that arrived on both topics with one stamp."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        images = {m.header.stamp: m for _, m in list(raw.history)}
        found = [(images[m.header.stamp], m) for _, m in list(jpeg.history) if m.header.stamp in images]
        if len(found) >= want:
            return found
        time.sleep(0.05)
    return []


def decoded(msg):
    return cv2.imdecode(np.frombuffer(msg.data, np.uint8), cv2.IMREAD_COLOR)


def raw_bgr(msg):
    return np.frombuffer(msg.data, np.uint8).reshape(msg.height, msg.width, 3)


def psnr(a, b):
    mse = float(np.mean((a.astype(float) - b.astype(float)) ** 2))
    return 10 * np.log10(255.0 ** 2 / max(mse, 1e-9))


class CompressedTopic(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_camera_compressed")
        cls.raw = {ns: Latest("/%s/camera/image_raw" % ns, Image) for ns in ("calibrated", "uncalibrated")}
        cls.jpeg = {ns: Latest("/%s/camera/image_raw/compressed" % ns, CompressedImage)
                    for ns in ("calibrated", "uncalibrated")}

    def test_the_jpeg_frame_is_the_raw_frame_of_its_stamp(self):
        found = pairs(self.raw["uncalibrated"], self.jpeg["uncalibrated"])
        self.assertTrue(found, "no compressed frame shares a stamp with a raw one")
        for raw, jpeg in found:
            self.assertEqual(jpeg.format, "jpeg")
            self.assertEqual(jpeg.header.frame_id, raw.header.frame_id)
            img = decoded(jpeg)
            self.assertIsNotNone(img, "the compressed frame does not decode as JPEG")
            self.assertEqual(img.shape, (raw.height, raw.width, 3))
            self.assertGreater(psnr(img, raw_bgr(raw)), 30.0)

    def test_jpeg_quality_is_the_parameters(self):
        sizes = {}
        for ns in ("calibrated", "uncalibrated"):
            found = pairs(self.raw[ns], self.jpeg[ns])
            self.assertTrue(found, ns)
            sizes[ns] = np.mean([len(j.data) for _, j in found])
            # the same quality the node was asked for: recoding the raw frame gives the same bytes
            quality = LOW_QUALITY if ns == "calibrated" else 80
            raw, jpeg = found[0]
            ok, again = cv2.imencode(".jpg", raw_bgr(raw), [cv2.IMWRITE_JPEG_QUALITY, quality])
            self.assertEqual(len(again), len(jpeg.data), ns)
        self.assertLess(sizes["calibrated"], 0.7 * sizes["uncalibrated"])


if __name__ == "__main__":
    rostest.rosrun("borfeo", "test_camera_compressed", CompressedTopic)
