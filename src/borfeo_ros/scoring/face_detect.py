"""Face detection (OpenCV Haar cascade) and the square face crop fed to the model.

Detection runs coarse-to-fine on downscaled grayscale copies (see
FaceDetector) for speed; the largest face wins (the robot's face fills the
frame; people walking by behind it are smaller).

The crop (see docs/scorer.md): a square centred on the box, of side
``max(w, h) * (1 + 2 * margin)``; parts outside the image are filled by
replicating the border; resized to 64x64 with area interpolation.
"""

import os
from typing import Optional, Sequence, Tuple

import cv2
import numpy as np

Box = Tuple[int, int, int, int]

DEFAULT_CASCADE = "haarcascade_frontalface_default.xml"
# Fraction of the box side added on each side of the (square) Haar box.
DEFAULT_MARGIN = 0.1
DEFAULT_DETECT_MAX_SIDE = 320
DEFAULT_COARSE_MAX_SIDE = 160
# Smallest face searched for, as a fraction of the image's shorter side: the
# robot's face fills much of the frame (0.25 of 480 px = 120 px).
DEFAULT_MIN_FACE_FRAC = 0.25


def to_gray(bgr: np.ndarray) -> np.ndarray:
    """uint8 HxWx3 BGR (or HxW gray) -> uint8 HxW gray."""
    img = np.asarray(bgr)
    if img.dtype != np.uint8:
        raise ValueError("expected a uint8 image, got dtype %s" % img.dtype)
    if not (img.ndim == 2 or (img.ndim == 3 and img.shape[2] == 3)):
        raise ValueError("expected an HxWx3 BGR image, got shape %s" % (img.shape,))
    if img.shape[0] < 1 or img.shape[1] < 1:
        raise ValueError("empty image %s" % (img.shape,))
    return img if img.ndim == 2 else cv2.cvtColor(img, cv2.COLOR_BGR2GRAY)


def validate_box(box: Sequence) -> Box:
    """A configured face box as (x, y, w, h) ints; ValueError if malformed."""
    try:
        vals = [float(v) for v in box]
    except (TypeError, ValueError):
        raise ValueError("face_box must be [x, y, w, h], got %r" % (box,)) from None
    if len(vals) != 4 or not all(np.isfinite(vals)):
        raise ValueError("face_box must be 4 finite numbers [x, y, w, h], got %r" % (box,))
    x, y, w, h = (int(round(v)) for v in vals)
    if w <= 0 or h <= 0:
        raise ValueError("face_box width and height must be positive, got %r" % (box,))
    return x, y, w, h


def clip_box(box: Box, shape) -> Optional[Box]:
    """Intersect a box with an image of ``shape`` (H, W, ...); None if nothing is left."""
    x, y, w, h = box
    H, W = shape[:2]
    x0, y0 = max(0, x), max(0, y)
    x1, y1 = min(W, x + w), min(H, y + h)
    if x1 <= x0 or y1 <= y0:
        return None
    return x0, y0, x1 - x0, y1 - y0


def square_crop(gray: np.ndarray, box: Box, margin: float = DEFAULT_MARGIN, size: int = 64) -> np.ndarray:
    """Square crop around ``box`` (x, y, w, h) with ``margin`` per side, resized to size x size."""
    if margin < 0:
        raise ValueError("margin must be >= 0")
    x, y, w, h = box
    side = max(w, h) * (1.0 + 2.0 * margin)
    cx, cy = x + w / 2.0, y + h / 2.0
    x0 = int(round(cx - side / 2.0))
    y0 = int(round(cy - side / 2.0))
    s = max(1, int(round(side)))
    H, W = gray.shape[:2]
    # Region inside the image, and how much to replicate on each side.
    ix0, iy0 = max(0, x0), max(0, y0)
    ix1, iy1 = min(W, x0 + s), min(H, y0 + s)
    if ix1 <= ix0 or iy1 <= iy0:
        raise ValueError("crop %s lies outside the %dx%d image" % ((x0, y0, s, s), W, H))
    patch = gray[iy0:iy1, ix0:ix1]
    top, left = iy0 - y0, ix0 - x0
    bottom, right = (y0 + s) - iy1, (x0 + s) - ix1
    if top or left or bottom or right:
        patch = cv2.copyMakeBorder(patch, top, bottom, left, right, cv2.BORDER_REPLICATE)
    interp = cv2.INTER_AREA if s > size else cv2.INTER_LINEAR
    return cv2.resize(patch, (size, size), interpolation=interp)


class FaceDetector:
    """Largest frontal face by OpenCV's Haar cascade, found coarse-to-fine.

    1. coarse: the whole gray image downscaled to ``coarse_max_side`` (160 px
       on the longer side), faces of at least ``min_face_frac`` of the
       shorter side, scale step ``coarse_scale_factor``; the largest wins;
    2. refine: a square region 1.6x that box, taken at ``detect_max_side``
       resolution (320 px for the whole frame), searched again for faces of
       0.75x..1.35x the coarse size with scale step ``scale_factor``; the
       refined box (nearest the coarse
       centre) is returned, or the coarse box if the refine finds none.

    Each frame is handled on its own (no tracking state), so results do not
    depend on earlier frames. ``coarse_max_side=None`` does a single pass at
    ``detect_max_side``; so does an image whose smallest wanted face
    (``min_face_frac``) would fall under the cascade's 24 px window at the
    coarse scale.
    """

    def __init__(self, cascade_path: Optional[str] = None, detect_max_side: int = DEFAULT_DETECT_MAX_SIDE,
                 scale_factor: float = 1.1, min_neighbors: int = 5, min_face_frac: float = DEFAULT_MIN_FACE_FRAC,
                 coarse_max_side: Optional[int] = DEFAULT_COARSE_MAX_SIDE, coarse_scale_factor: float = 1.2):
        if cascade_path is None:
            cascade_path = os.path.join(cv2.data.haarcascades, DEFAULT_CASCADE)
        if not os.path.isfile(cascade_path):
            raise FileNotFoundError("Haar cascade not found: %s" % cascade_path)
        self.cascade = cv2.CascadeClassifier(cascade_path)
        if self.cascade.empty():
            raise ValueError("could not load Haar cascade %s" % cascade_path)
        if scale_factor <= 1.0 or coarse_scale_factor <= 1.0:
            raise ValueError("scale factors must be > 1")
        for name, v in (("detect_max_side", detect_max_side), ("coarse_max_side", coarse_max_side)):
            if v is not None and v < 48:
                raise ValueError("%s must be >= 48 pixels" % name)
        if not 0.0 < min_face_frac <= 1.0:
            raise ValueError("min_face_frac must be within (0, 1]")
        self.detect_max_side = detect_max_side
        self.coarse_max_side = coarse_max_side
        self.scale_factor = float(scale_factor)
        self.coarse_scale_factor = float(coarse_scale_factor)
        self.min_neighbors = int(min_neighbors)
        self.min_face_frac = float(min_face_frac)

    def _scales(self, shape):
        """(first-pass scale, refine scale or None) for an image of ``shape``.

        The first pass runs at the coarse scale unless faces of
        ``min_face_frac`` would be smaller than the cascade's 24 px window
        there; then it runs once at the detect scale, with no refine.
        """
        H, W = shape[:2]
        fine = min(1.0, self.detect_max_side / float(max(H, W))) if self.detect_max_side else 1.0
        if not self.coarse_max_side:
            return fine, None
        coarse = min(1.0, self.coarse_max_side / float(max(H, W)))
        coarse = max(coarse, 24.0 / (self.min_face_frac * min(H, W)))
        if coarse >= fine:
            return fine, None
        return coarse, fine

    @staticmethod
    def _resized(img, scale):
        if scale >= 1.0:
            return img
        H, W = img.shape[:2]
        size = (max(1, int(round(W * scale))), max(1, int(round(H * scale))))
        return cv2.resize(img, size, interpolation=cv2.INTER_AREA)

    def _detect(self, img, min_side, max_side=None, scale_factor=None):
        if min(img.shape[:2]) < min_side:
            return []
        kw = {}
        if max_side:
            kw["maxSize"] = (int(max_side), int(max_side))
        faces = self.cascade.detectMultiScale(img, scaleFactor=scale_factor or self.scale_factor,
                                              minNeighbors=self.min_neighbors,
                                              minSize=(int(min_side), int(min_side)), **kw)
        return [tuple(int(v) for v in f) for f in (faces if len(faces) else [])]

    def detect_all(self, gray: np.ndarray):
        """All face boxes (x, y, w, h) of the first pass, in ``gray``'s coordinates, largest first."""
        scale, refine = self._scales(gray.shape)
        small = self._resized(gray, scale)
        min_side = max(24, int(round(self.min_face_frac * min(gray.shape[:2]) * scale)))
        sf = self.coarse_scale_factor if refine else self.scale_factor
        boxes = []
        for (x, y, w, h) in self._detect(small, min_side, scale_factor=sf):
            box = clip_box((int(round(x / scale)), int(round(y / scale)),
                            int(round(w / scale)), int(round(h / scale))), gray.shape)
            if box is not None:
                boxes.append(box)
        boxes.sort(key=lambda b: b[2] * b[3], reverse=True)
        return boxes

    def _refine(self, gray, box, scale):
        H, W = gray.shape[:2]
        x, y, w, h = box
        side = 1.6 * max(w, h)
        cx, cy = x + w / 2.0, y + h / 2.0
        rx0, ry0 = max(0, int(cx - side / 2)), max(0, int(cy - side / 2))
        rx1, ry1 = min(W, int(cx + side / 2)), min(H, int(cy + side / 2))
        roi = self._resized(gray[ry0:ry1, rx0:rx1], scale)
        sw = max(w, h) * scale
        found = self._detect(roi, max(24, int(0.75 * sw)), int(1.35 * sw) + 1)
        if not found:
            return box

        def dist(f):
            fx, fy, fw, fh = f
            return (rx0 + (fx + fw / 2.0) / scale - cx) ** 2 + (ry0 + (fy + fh / 2.0) / scale - cy) ** 2

        fx, fy, fw, fh = min(found, key=dist)
        refined = (int(round(rx0 + fx / scale)), int(round(ry0 + fy / scale)),
                   int(round(fw / scale)), int(round(fh / scale)))
        return clip_box(refined, gray.shape) or box

    def detect(self, gray: np.ndarray) -> Optional[Box]:
        """The largest face (x, y, w, h) in ``gray``, or None."""
        boxes = self.detect_all(gray)
        if not boxes:
            return None
        _, refine = self._scales(gray.shape)
        return self._refine(gray, boxes[0], refine) if refine else boxes[0]
