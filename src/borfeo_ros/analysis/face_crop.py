"""Face crops for rating stimuli and the report's gallery: the same face position and size in every picture.

Rating studies show faces cropped alike, not whole camera frames with the
lab, a flag or a uniform in view.  :func:`align_face` finds the 478 face-mesh
landmarks (mediapipe, as ``simface.twin`` does) and maps the two outer eye
corners (landmarks 33 and 263; they move little between expressions, unlike
brows, mouth and jaw) to fixed points of a square output: centred, at
``EYE_Y`` of the height, ``EYE_DISTANCE`` of the width apart.  So every
stimulus shows the face at one scale and place, whatever the camera framing
or an open mouth does to the face's outline.

No ROS here.
"""

import contextlib
import os
import re
import sys
import tempfile

import cv2
import numpy as np

DEFAULT_SIZE = 400
# Outer eye corners in the crop, as fractions of its side: the face (hairline
# 0.5 eye distances above the eyes, chin 1.2 below, 1.6 wide) then spans about
# 0.17..0.89 of the height and two thirds of the width.
EYE_Y = 0.38
EYE_DISTANCE = 0.42
RIGHT_EYE_OUTER, LEFT_EYE_OUTER = 33, 263
# What mediapipe's native loggers (absl, TFLite) print on every face-mesh load: about the model's
# graph, not the image, and no environment variable (GLOG_minloglevel, TF_CPP_MIN_LOG_LEVEL) stops it.
MEDIAPIPE_NOISE = re.compile(
    r"W\d{4} [\d:.]+ +\d+ (inference_feedback_manager|landmark_projection_calculator)\.cc:\d+\] "
    r"|INFO: Created TensorFlow Lite XNNPACK delegate for CPU\.$"
    r"|WARNING: All log messages before absl::InitializeLog\(\) is called are written to STDERR$")
CROP_MODES = ("face", "frame")


class FaceCropError(ValueError):
    """No face (or no landmark model) to crop an image by; the message says which image."""


def eye_corners(bgr, landmarks=None):
    """((x, y) of landmark 33, (x, y) of landmark 263), image pixels.

    ``landmarks``: a callable bgr -> (478, >=2) array; default the face mesh
    of ``simface.twin.detect_landmarks`` (mediapipe).
    """
    if landmarks is None:
        from borfeo_ros.simface.twin import detect_landmarks
        with native_stderr_without(MEDIAPIPE_NOISE):
            lm = detect_landmarks(bgr)
    else:
        lm = landmarks(bgr)
    lm = np.asarray(lm, dtype=float)
    if lm.ndim != 2 or lm.shape[0] <= LEFT_EYE_OUTER or lm.shape[1] < 2:
        raise FaceCropError("expected (478, 2+) landmarks, got shape %s" % (lm.shape,))
    return lm[RIGHT_EYE_OUTER, :2], lm[LEFT_EYE_OUTER, :2]


@contextlib.contextmanager
def native_stderr_without(noise):
    """Run the block with the process's stderr (file descriptor 2, where C++ libraries write) caught, then
    write on every line of it that ``noise`` does not match: real errors still show, after the block."""
    sys.stderr.flush()
    try:
        saved = os.dup(2)
    except OSError:             # no stderr at all: nothing to keep clean
        yield
        return
    with tempfile.TemporaryFile() as caught:
        os.dup2(caught.fileno(), 2)
        try:
            yield
        finally:
            sys.stderr.flush()
            os.dup2(saved, 2)
            os.close(saved)
            caught.seek(0)
            lines = caught.read().decode("utf-8", "replace").splitlines(True)
            kept = "".join(line for line in lines if not noise.match(line))
            if kept:
                sys.stderr.write(kept)
                sys.stderr.flush()


def alignment(p_right, p_left, size=DEFAULT_SIZE):
    """2x3 similarity transform that puts the two eye corners at their places in a ``size`` square."""
    src = np.asarray([p_right, p_left], dtype=float)
    d = src[1] - src[0]
    dist = float(np.hypot(*d))
    if not dist > 1.0:
        raise FaceCropError("the eye corners are %.2f px apart; no usable face" % dist)
    scale = EYE_DISTANCE * size / dist
    angle = np.arctan2(d[1], d[0])
    c, s = scale * np.cos(-angle), scale * np.sin(-angle)
    rot = np.array([[c, -s], [s, c]])
    mid = src.mean(axis=0)
    target = np.array([0.5 * size, EYE_Y * size])
    return np.hstack([rot, (target - rot @ mid)[:, None]])


def align_face(bgr, size=DEFAULT_SIZE, landmarks=None):
    """The face of ``bgr`` in a ``size`` x ``size`` crop (see the module doc); border pixels replicated."""
    img = np.asarray(bgr)
    if img.ndim != 3 or img.shape[2] != 3 or img.dtype != np.uint8:
        raise FaceCropError("expected an HxWx3 uint8 BGR image, got %s %s" % (img.dtype, img.shape))
    try:
        right, left = eye_corners(img, landmarks)
    except ValueError as e:   # mediapipe found no face
        raise FaceCropError(str(e)) from None
    m = alignment(right, left, size)
    scale = float(np.hypot(m[0, 0], m[0, 1]))
    interp = cv2.INTER_AREA if scale < 1 else cv2.INTER_CUBIC
    return cv2.warpAffine(img, m, (int(size), int(size)), flags=interp, borderMode=cv2.BORDER_REPLICATE)
