"""The report gallery's faces: one crop per image, framed alike, and the full frame it came from.

A whole camera frame shows the face in a third of its width, too small to
compare expressions by. Each gallery image is cropped as ``export_stimuli
--crop face`` crops stimuli (:func:`analysis.face_crop.align_face`: the eye
corners at fixed places of a square). Where the landmarks find no face (or
mediapipe is missing), the square around the run's locked face box
(run.yaml ``face_box_locked``, the box every frame was scored in) is used,
else the box the scorer's detector finds on the image, else the whole frame.
Each crop says which of these made it. No ROS here.
"""

import cv2
import numpy as np

from borfeo_ros.analysis.face_crop import FaceCropError, align_face
from borfeo_ros.scoring.face_detect import square_crop, to_gray, validate_box

CROP_SIZE = 300          # px side of a gallery face: three in a row on the page
JPEG_QUALITY = 90        # crops and full frames: a page of six faces in PNG was 2.3 MB, in JPEG about 1
# A face box (the Haar detector's, or the locked one) spans about the face's width; the aligned
# crop shows the face in two thirds of its width, so a box crop adds a quarter of the box each side.
BOX_MARGIN = 0.25

ALIGNED, LOCKED_BOX, DETECTED_BOX, WHOLE_FRAME = ("aligned on the eyes", "the run's locked face box",
                                                  "the detector's face box", "whole frame: no face found")


def locked_box(meta):
    """run.yaml's ``face_box_locked`` as (x, y, w, h), else None (not locked, or malformed)."""
    box = meta.get("face_box_locked")
    if not box:
        return None
    try:
        return validate_box(box)
    except ValueError:
        return None


class FaceCropper:
    """Crops a run's images for the gallery (see the module doc).

    ``landmarks``: a callable bgr -> (478, 2+) array that replaces the face
    mesh (as ``align_face`` takes it); ``detector``: an object with
    ``detect(gray) -> (x, y, w, h) or None`` that replaces the Haar detector
    (``scoring.face_detect.FaceDetector``, the scorer's).
    """

    def __init__(self, meta, size=CROP_SIZE, landmarks=None, detector=None):
        self.size = int(size)
        self.box = locked_box(meta)
        self.landmarks = landmarks
        self.detector = detector
        self.mesh_problem = None         # why the face mesh cannot run at all, once it failed so

    def _detected_box(self, bgr):
        if self.detector is None:
            from borfeo_ros.scoring.face_detect import FaceDetector
            self.detector = FaceDetector()
        box = self.detector.detect(to_gray(bgr))
        return validate_box(box) if box is not None else None

    def crop(self, bgr):
        """(crop, how): a ``size`` square of the face (or the whole frame ``size`` wide) and what framed it."""
        if self.mesh_problem is None:
            try:
                return align_face(bgr, size=self.size, landmarks=self.landmarks), ALIGNED
            except FaceCropError:
                pass
            except (RuntimeError, ImportError) as e:     # no landmark model: not worth asking per image
                self.mesh_problem = str(e)
        for how in (LOCKED_BOX, DETECTED_BOX):
            box = self.box if how == LOCKED_BOX else self._detected_box(bgr)
            if box is None:
                continue
            try:
                return square_crop(bgr, box, margin=BOX_MARGIN, size=self.size), how
            except ValueError:       # a box outside this image
                continue
        h, w = bgr.shape[:2]
        height = max(1, int(round(h * self.size / float(w))))
        return cv2.resize(bgr, (self.size, height), interpolation=cv2.INTER_AREA), WHOLE_FRAME


def jpeg(bgr):
    """The image's JPEG bytes at JPEG_QUALITY; None if it cannot be encoded."""
    ok, buf = cv2.imencode(".jpg", np.ascontiguousarray(bgr), [cv2.IMWRITE_JPEG_QUALITY, JPEG_QUALITY])
    return buf.tobytes() if ok else None
