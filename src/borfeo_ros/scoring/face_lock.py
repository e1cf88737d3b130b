"""Locking the face box for a run on a robot whose head does not move.

Nikola's head axes are fixed during a run, so the face stays where it was at
neutral. The Haar detector, run on every frame, loses faces with a wide-open
jaw or shut lids -- exactly the poses an optimizer explores -- and every such
frame is a trial lost. Locked, the box found on the neutral face is used for
every frame: no detection, no lost face, the same framing throughout (and about
a sixth of the per-frame cost: 1.3 ms against 8.5 ms, docs/benchmarks.md).

``lock_box`` turns the results of a few neutral frames into the box to lock;
``FaceBoxLock`` holds it on a backend that takes a fixed ``face_box``
(mini-Xception, py-feat) and restores the backend's own setting on release.

Locked, the detector no longer says whether a face is there at all: a covered
lens, a moved camera or a person in front would still be scored. So every
locked frame is compared with the neutral frames it was locked on
(``LockedFaceCheck``): the crop must correlate with the neutral crop and keep
its contrast. Expressions change a face far less than either fault does
(measured on the simulated face: extreme poses correlate >= 0.79 and keep
0.97-1.07 of the contrast; a covered lens keeps 0.03, a camera moved by a
quarter face correlates 0.45).
"""

from __future__ import annotations

from typing import List, Optional, Sequence

import cv2
import numpy as np

from .face_detect import validate_box
from .result import no_face_result

CHECK_SIZE = 32               # px side of the grey crops compared
MIN_SIMILARITY = 0.5          # correlation with the neutral crop
CONTRAST_RANGE = (0.5, 2.0)   # contrast relative to the neutral crop
# A box locked before on the same camera is kept when today's lock is within this share of the
# face's side of it: the detector's jitter. Locked on 5 neutral frames of the simulated camera,
# 30 times, the box moved up to 5.1% (two modes, 272 and 288 px wide); the scores follow the
# crop (one frame's happiness: 0.34 in one, 0.14 in the other), so runs that share the scores
# of their trials must share the box.
KEEP_SHIFT = 0.08


class FaceLockError(RuntimeError):
    """The neutral frames do not show one face steadily enough to lock its box."""


def lock_box(results: Sequence, min_found: Optional[int] = None, max_shift: float = 0.15) -> List[int]:
    """The median [x, y, w, h] of the faces found in ``results`` (EmotionResults
    of neutral frames, detector on).

    At least ``min_found`` (default: more than half) must show a face, and the
    boxes must agree: each within ``max_shift`` x the median side of the
    median box's centre and size (else the head moved, or the detector
    jumped between faces: no lock)."""
    results = list(results)
    if not results:
        raise FaceLockError("no frames to lock the face box on")
    need = len(results) // 2 + 1 if min_found is None else int(min_found)
    boxes = np.array([r.face_box for r in results if r.face_found and r.face_box], dtype=float)
    if len(boxes) < max(1, need):
        raise FaceLockError("a face was found on %d of %d neutral frames (%d needed)"
                            % (len(boxes), len(results), need))
    med = np.median(boxes, axis=0)
    side = float(max(med[2], med[3]))
    centres = boxes[:, :2] + boxes[:, 2:] / 2.0
    c0 = med[:2] + med[2:] / 2.0
    worst = float(max(np.max(np.abs(centres - c0)), np.max(np.abs(boxes[:, 2:] - med[2:]))))
    if worst > max_shift * side:
        raise FaceLockError("the face boxes on the neutral frames disagree by %.0f px (more than %.0f%% of "
                            "the %.0f px face): is the head moving?" % (worst, 100 * max_shift, side))
    return [int(round(v)) for v in med]


def boxes_agree(box, other, share=KEEP_SHIFT):
    """Whether two [x, y, w, h] boxes have centres and sides within `share` of the first's side."""
    a, b = np.asarray(box, dtype=float), np.asarray(other, dtype=float)
    side = float(max(a[2], a[3]))
    shift = max(np.max(np.abs((a[:2] + a[2:] / 2.0) - (b[:2] + b[2:] / 2.0))), np.max(np.abs(a[2:] - b[2:])))
    return bool(shift <= share * side)


def _grey_crop(bgr, box):
    """The box of a BGR (or grey) frame as a CHECK_SIZE^2 float vector (clipped to the frame)."""
    img = np.asarray(bgr)
    grey = cv2.cvtColor(img, cv2.COLOR_BGR2GRAY) if img.ndim == 3 else img
    x, y, w, h = [int(v) for v in box]
    x0, y0 = max(0, x), max(0, y)
    x1, y1 = min(grey.shape[1], x + w), min(grey.shape[0], y + h)
    if x1 - x0 < 2 or y1 - y0 < 2:
        return None
    return cv2.resize(grey[y0:y1, x0:x1], (CHECK_SIZE, CHECK_SIZE),
                      interpolation=cv2.INTER_AREA).astype(np.float64).ravel()


class LockedFaceCheck:
    """Is the face locked at neutral still in its box? Compares a frame's crop
    with the mean neutral crop: correlation and contrast."""

    def __init__(self, neutral_frames, box, min_similarity=MIN_SIMILARITY, contrast_range=CONTRAST_RANGE):
        crops = [c for c in (_grey_crop(f, box) for f in neutral_frames) if c is not None]
        if not crops:
            raise FaceLockError("no neutral frame to check locked frames against")
        self.reference = np.mean(crops, axis=0)
        self._ref = self.reference - self.reference.mean()
        self._ref_std = float(np.std(self.reference))
        if self._ref_std < 1e-6:
            raise FaceLockError("the neutral frames are blank inside the face box")
        self.box = list(box)
        self.min_similarity = float(min_similarity)
        self.contrast_range = tuple(float(v) for v in contrast_range)

    def figures(self, bgr):
        """(correlation, contrast ratio) of a frame's crop against the neutral one."""
        crop = _grey_crop(bgr, self.box)
        if crop is None:
            return 0.0, 0.0
        c = crop - crop.mean()
        norm = float(np.linalg.norm(c)) * float(np.linalg.norm(self._ref))
        corr = float(c @ self._ref / norm) if norm > 1e-9 else 0.0
        return corr, float(np.std(crop)) / self._ref_std

    def change(self, bgr):
        """1 - the correlation of a frame's crop with the neutral one (0: as at neutral)."""
        return 1.0 - self.figures(bgr)[0]

    def problem(self, bgr):
        """'' when the face is there, else why not (one line)."""
        corr, contrast = self.figures(bgr)
        lo, hi = self.contrast_range
        if not lo <= contrast <= hi:
            return ("the locked face box has %.2f of the neutral face's contrast (covered lens, light off?)"
                    % contrast)
        if corr < self.min_similarity:
            return ("the locked face box no longer shows the face seen at neutral (correlation %.2f < %.2f: "
                    "camera or head moved, something in front?)" % (corr, self.min_similarity))
        return ""


class FaceBoxLock:
    """Lock / release a fixed face box on a backend with a ``face_box`` attribute;
    ``score`` scores a frame with the lock and its check."""

    def __init__(self, backend):
        if not hasattr(backend, "face_box"):
            raise ValueError("backend %s cannot take a fixed face box" % getattr(backend, "name", backend))
        self.backend = backend
        self.configured = backend.face_box      # a ~face_box given by the operator stays the fallback
        self.box: Optional[List[int]] = None
        self.check: Optional[LockedFaceCheck] = None

    @property
    def locked(self):
        """Whether a face box is locked."""
        return self.box is not None

    def lock(self, box, neutral_frames=()):
        """Lock ``box``; with ``neutral_frames`` every locked frame is checked against them."""
        box = list(validate_box(box))
        self.check = LockedFaceCheck(neutral_frames, box) if len(neutral_frames) else None
        self.box = box
        self.backend.face_box = self.box
        return self.box

    def release(self):
        """Drop the lock and its check; the backend goes back to the configured box."""
        self.box = None
        self.check = None
        self.backend.face_box = self.configured

    def score(self, bgr):
        """The backend's result for one frame; locked, a frame that fails the
        check is a frame without a face (with the reason as its message)."""
        if self.check is not None:
            why = self.check.problem(bgr)
            if why:
                return no_face_result(self.backend.name, self.backend.version, why)
        return self.backend.score(bgr)

    def relock(self, results, neutral_frames, max_shift=0.15, keep=None):
        """Lock again on a fresh look at neutral: (box, moved px; None when
        nothing was locked before). `keep`, a box locked before on this camera,
        is locked instead when the look agrees with it (boxes_agree). Refused
        (FaceLockError) when the neutral frames do not show one steady face."""
        box = lock_box(results, max_shift=max_shift)
        if keep and boxes_agree(box, keep):
            box = [int(v) for v in keep]
        before = self.box
        self.lock(box, neutral_frames)
        if before is None:
            return box, None
        moved = float(max(abs(a - b) for a, b in zip(box, before)))
        return box, moved

    def detecting(self):
        """Context: the detector on for a moment (to look at neutral), lock restored after."""
        lock = self

        class _Ctx:
            def __enter__(self):
                lock.backend.face_box = None
                return lock

            def __exit__(self, *exc):
                lock.backend.face_box = lock.box if lock.box is not None else lock.configured
                return False

        return _Ctx()
