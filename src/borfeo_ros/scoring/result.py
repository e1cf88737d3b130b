"""The one result type every scoring backend returns."""

from dataclasses import dataclass
from typing import Iterable, Optional, Tuple

import numpy as np

from borfeo_ros.emotions import EMOTIONS

N_EMOTIONS = len(EMOTIONS)


@dataclass
class EmotionResult:
    """Emotion probabilities for one frame (or the mean of several).

    ``scores`` is in project order (``borfeo_ros.emotions.EMOTIONS``), sums to
    ~1 when a face was found and is all zeros when none was.
    """

    scores: np.ndarray
    face_found: bool
    face_box: Optional[Tuple[int, int, int, int]]  # x, y, w, h in the input image
    backend: str
    version: str
    message: str = ""

    def as_dict(self):
        """Label -> probability, in project order."""
        return {name: float(p) for name, p in zip(EMOTIONS, self.scores)}

    def top(self):
        """The most probable label, or None when no face was found."""
        if not self.face_found:
            return None
        return EMOTIONS[int(np.argmax(self.scores))]


def no_face_result(backend, version, message="no face found"):
    """The EmotionResult of a frame without a face: zero scores, `message` saying why."""
    return EmotionResult(
        scores=np.zeros(N_EMOTIONS, dtype=np.float64),
        face_found=False,
        face_box=None,
        backend=backend,
        version=version,
        message=message,
    )


def average_results(results: Iterable[EmotionResult]) -> EmotionResult:
    """Mean probabilities over the frames that had a face.

    ``face_found`` is True if any frame had one; the face box is the last one
    seen. With no face in any frame the scores are zeros. Backend/version come
    from the results (they must agree: mixing backends is a bug).
    """
    results = list(results)
    if not results:
        raise ValueError("average_results needs at least one result")
    pairs = {(r.backend, r.version) for r in results}
    if len(pairs) > 1:
        raise ValueError("cannot average results of different backends/versions: %s" % sorted(pairs))
    backend, version = results[0].backend, results[0].version
    with_face = [r for r in results if r.face_found]
    if not with_face:
        # Why, when a frame said more than "no face found" (a locked box's check).
        why = sorted({r.message for r in results if r.message and r.message != "no face found"})
        return no_face_result(backend, version, "no face in any of %d frames%s"
                              % (len(results), " (%s)" % "; ".join(why) if why else ""))
    scores = np.mean([np.asarray(r.scores, dtype=np.float64) for r in with_face], axis=0)
    return EmotionResult(
        scores=scores,
        face_found=True,
        face_box=with_face[-1].face_box,
        backend=backend,
        version=version,
        message="face in %d of %d frames" % (len(with_face), len(results)),
    )
