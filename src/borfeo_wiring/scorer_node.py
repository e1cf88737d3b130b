"""scorer_node: /borfeo/score (ScoreImage) on an image, or on camera frames
(nodes/scorer_node runs main()).

An image in the request is scored. An empty one means: average the next
n_frames camera frames stamped at or after not_before (never an older one),
or fail with a message when the camera stays silent. The model loads once,
when the node starts; a missing model fails the node at once, clearly.

/borfeo/lock_face_box (LockFaceBox) locks the box of the face found at
neutral for the scores that follow (scoring/face_lock.py), or releases it.
"""

import collections
import threading
import time

import numpy as np
import rospy
from sensor_msgs.msg import Image

from borfeo.msg import EmotionScores
from borfeo.srv import LockFaceBox, LockFaceBoxResponse, ScoreImage, ScoreImageResponse
from borfeo_ros.emotions import EMOTIONS
from borfeo_ros.scoring import BackendUnavailable, ImageDecodeError, average_results, decode_image, make_backend
from borfeo_ros.scoring.face_lock import FaceBoxLock, FaceLockError
from borfeo_ros.scoring.frame_buffer import FrameBuffer

LOCK_FRAMES = 5       # neutral frames a lock takes its box from


def scores_msg(result, stamp, n_frames):
    msg = EmotionScores(labels=list(EMOTIONS), scores=[float(s) for s in result.scores],
                        face_found=bool(result.face_found),
                        face_box=list(result.face_box) if result.face_box else [],
                        n_frames=n_frames, backend="%s %s" % (result.backend, result.version))
    msg.header.stamp = stamp
    return msg


class ScorerNode:
    def __init__(self):
        p = rospy.get_param
        name = p("~backend", "minixception")
        options = dict(p("~backend_options", {}) or {})
        face_box = p("~face_box", [])
        if face_box:
            options["face_box"] = [int(v) for v in face_box]
        self.default_frames = int(p("~n_frames", 3))
        self.frame_timeout = float(p("~frame_timeout", 5.0))
        self.max_pixels = int(p("~max_pixels", 4096 * 4096))
        t0 = time.perf_counter()
        try:
            self.backend = make_backend(name, **options)
        except (BackendUnavailable, ValueError) as e:
            rospy.logfatal("scorer_node: cannot load backend %r: %s", name, e)
            raise SystemExit(2)
        rospy.loginfo("scorer_node: %s %s loaded in %.2f s", self.backend.name, self.backend.version,
                      time.perf_counter() - t0)
        rospy.set_param("/borfeo/scorer/backend", self.backend.name)
        rospy.set_param("/borfeo/scorer/version", self.backend.version)
        self.model_lock = threading.Lock()
        self.frames = FrameBuffer(int(p("~buffer", 30)))
        self.latencies = collections.deque(maxlen=200)
        self.n_scored = self.n_reported = 0
        self.pub = rospy.Publisher("borfeo/scores", EmotionScores, queue_size=10)
        rospy.Subscriber("camera/image_raw", Image, self.on_frame, queue_size=2, buff_size=2 ** 24)
        # Backends without a fixed-box option cannot be locked: the service says so.
        self.lock = FaceBoxLock(self.backend) if hasattr(self.backend, "face_box") else None
        rospy.Service("borfeo/score", ScoreImage, self.on_score)
        rospy.Service("borfeo/lock_face_box", LockFaceBox, self.on_lock)
        rospy.Timer(rospy.Duration(30.0), self.report_latency)

    def on_frame(self, msg):
        self.frames.add(msg)

    def decode(self, msg):
        return decode_image(msg.encoding, msg.height, msg.width, msg.step, msg.data, msg.is_bigendian,
                            max_pixels=self.max_pixels)

    def score_one(self, bgr):
        t0 = time.perf_counter()
        with self.model_lock:
            result = self.lock.score(bgr) if self.lock is not None else self.backend.score(bgr)
        self.latencies.append(time.perf_counter() - t0)
        self.n_scored += 1
        return result

    def on_score(self, req):
        t_request = time.perf_counter()
        wait, change = 0.0, -1.0
        try:
            if req.image.width or req.image.height or len(req.image.data):
                result = self.score_one(self.decode(req.image))
                stamp, n = req.image.header.stamp, 1
            else:
                n = req.n_frames or self.default_frames
                if n > self.frames.size:
                    msg = "asked to average %d frames; the scorer keeps %d (~buffer)" % (n, self.frames.size)
                    return ScoreImageResponse(success=False, message=msg)
                frames = self.frames.wait(n, req.not_before, self.frame_timeout, rospy.is_shutdown)
                wait = time.perf_counter() - t_request
                if len(frames) < n:
                    msg = ("camera: got %d of %d frames stamped after %.3f within %.1f s (is %s publishing?)"
                           % (len(frames), n, req.not_before.to_sec(), self.frame_timeout,
                              rospy.resolve_name("camera/image_raw")))
                    rospy.logwarn("score: %s", msg)
                    return ScoreImageResponse(success=False, message=msg)
                images = [self.decode(f) for f in frames]
                result = average_results([self.score_one(bgr) for bgr in images])
                stamp = frames[-1].header.stamp
                check = self.lock.check if self.lock is not None else None
                change = min(check.change(bgr) for bgr in images) if check is not None else -1.0
        except ImageDecodeError as e:
            rospy.logwarn("score: bad image: %s", e)
            return ScoreImageResponse(success=False, message="bad image: %s" % e)
        scores = scores_msg(result, stamp, n)
        self.pub.publish(scores)
        message = result.message or ("top: %s %.2f" % (EMOTIONS[int(np.argmax(result.scores))],
                                                       float(np.max(result.scores))))
        return ScoreImageResponse(success=True, message=message, scores=scores, wait_seconds=wait,
                                  inference_seconds=time.perf_counter() - t_request - wait,
                                  change_from_neutral=change)

    def on_lock(self, req):
        if self.lock is None:
            return LockFaceBoxResponse(success=False, moved=-1.0,
                                       message="backend %s cannot lock a face box" % self.backend.name)
        if not req.lock:
            with self.model_lock:
                self.lock.release()
            rospy.loginfo("scorer_node: face box released; the detector runs on every frame")
            return LockFaceBoxResponse(success=True, message="released", moved=-1.0)
        n = req.n_frames or LOCK_FRAMES
        frames = self.frames.wait(n, req.not_before, self.frame_timeout, rospy.is_shutdown)
        if len(frames) < n:
            return LockFaceBoxResponse(success=False, moved=-1.0, message="camera: got %d of %d neutral frames "
                                       "within %.1f s" % (len(frames), n, self.frame_timeout))
        try:
            images = [self.decode(f) for f in frames]
            with self.model_lock, self.lock.detecting():
                results = [self.backend.score(img) for img in images]
            with self.model_lock:
                box, moved = self.lock.relock(results, images, keep=list(req.keep_box) or None)
        except (ImageDecodeError, FaceLockError) as e:
            return LockFaceBoxResponse(success=False, moved=-1.0, message="no lock: %s" % e)
        rospy.loginfo("scorer_node: face box locked at %s%s", box,
                      "" if moved is None else " (moved %.0f px)" % moved)
        return LockFaceBoxResponse(success=True, message="locked at %s" % box, face_box=box,
                                   moved=-1.0 if moved is None else moved)

    def report_latency(self, _event):
        if self.n_scored != self.n_reported:
            self.n_reported = self.n_scored
            ms = np.array(self.latencies) * 1000.0
            rospy.loginfo("scorer_node: per-frame latency p50 %.1f ms, p95 %.1f ms (%d frames)",
                          np.percentile(ms, 50), np.percentile(ms, 95), len(ms))


def main():
    rospy.init_node("scorer_node")
    ScorerNode()
    rospy.spin()

