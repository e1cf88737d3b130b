"""Locking the face box for a run on a robot whose head does not move.

Nikola's head axes are fixed during a run, so the face stays where it was at
neutral. The Haar detector, run on every frame, loses faces with a wide-open
jaw or shut lids -- exactly the poses an optimizer explores -- and every such
frame is a trial lost. Locked, the box found on the neutral face is used for
every frame: no detection, no lost face, the same framing throughout (and a
third of the per-frame cost, docs/benchmarks.md).

``lock_box`` turns the results of a few neutral frames into the box to lock;
``FaceBoxLock`` holds it on a backend that takes a fixed ``face_box``
(mini-Xception, py-feat) and restores the backend's own setting on release.
"""

from __future__ import annotations

from typing import List, Optional, Sequence

import numpy as np

from .face_detect import validate_box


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


class FaceBoxLock:
    """Lock / release a fixed face box on a backend with a ``face_box`` attribute."""

    def __init__(self, backend):
        if not hasattr(backend, "face_box"):
            raise ValueError("backend %s cannot take a fixed face box" % getattr(backend, "name", backend))
        self.backend = backend
        self.configured = backend.face_box      # a ~face_box given by the operator stays the fallback
        self.box: Optional[List[int]] = None

    @property
    def locked(self):
        return self.box is not None

    def lock(self, box):
        self.box = list(validate_box(box))
        self.backend.face_box = self.box
        return self.box

    def release(self):
        self.box = None
        self.backend.face_box = self.configured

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
