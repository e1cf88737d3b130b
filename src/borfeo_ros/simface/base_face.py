"""The neutral base photo and its landmarks (a folder made by `twin.py`)."""

import os

import cv2
import numpy as np
import yaml

from . import topology
from .twin import IMAGE_FILE, LANDMARKS_CSV, LANDMARKS_FILE, META_FILE


class BaseFace:
    """`image` (H x W x 3 uint8 BGR) and `landmarks` (478 x 3 float64, pixels)."""

    def __init__(self, folder, width=None, height=None):
        if not os.path.isdir(folder):
            raise FileNotFoundError("base face folder %s: no such folder (make one with "
                                    "scripts/make_face_twin)" % folder)
        self.folder = folder
        meta = {}
        meta_path = os.path.join(folder, META_FILE)
        if os.path.isfile(meta_path):
            with open(meta_path) as f:
                meta = yaml.safe_load(f) or {}
        self.meta = meta
        image_path = os.path.join(folder, meta.get("image", IMAGE_FILE))
        image = cv2.imread(image_path, cv2.IMREAD_COLOR)
        if image is None:
            raise FileNotFoundError("base face %s: cannot read %s" % (folder, image_path))
        lm_path = os.path.join(folder, meta.get("landmarks", LANDMARKS_FILE))
        if os.path.isfile(lm_path):
            landmarks = np.load(lm_path).astype(np.float64)
        elif os.path.isfile(os.path.join(folder, LANDMARKS_CSV)):
            landmarks = np.loadtxt(os.path.join(folder, LANDMARKS_CSV), delimiter=",", skiprows=1)
        else:
            raise FileNotFoundError("base face %s: no %s or %s" % (folder, LANDMARKS_FILE, LANDMARKS_CSV))
        if landmarks.shape != (topology.N_VERTICES, 3):
            raise ValueError("base face %s: landmarks must be %d x 3, got %s"
                             % (folder, topology.N_VERTICES, landmarks.shape))
        if width and height and (width, height) != (image.shape[1], image.shape[0]):
            image, landmarks = _fit(image, landmarks, int(width), int(height))
        self.image = image
        self.landmarks = landmarks

    @property
    def size(self):
        """(width, height) of the photo."""
        return self.image.shape[1], self.image.shape[0]


def _fit(image, landmarks, width, height):
    """Scale to cover width x height, then crop the centre."""
    h0, w0 = image.shape[:2]
    scale = max(width / float(w0), height / float(h0))
    interp = cv2.INTER_AREA if scale < 1 else cv2.INTER_LINEAR
    resized = cv2.resize(image, (max(width, int(round(w0 * scale))), max(height, int(round(h0 * scale)))),
                         interpolation=interp)
    x0 = (resized.shape[1] - width) // 2
    y0 = (resized.shape[0] - height) // 2
    out = np.ascontiguousarray(resized[y0:y0 + height, x0:x0 + width])
    lm = landmarks.copy()
    lm[:, 0] = landmarks[:, 0] * resized.shape[1] / float(w0) - x0
    lm[:, 1] = landmarks[:, 1] * resized.shape[0] / float(h0) - y0
    lm[:, 2] = landmarks[:, 2] * scale
    return out, lm
