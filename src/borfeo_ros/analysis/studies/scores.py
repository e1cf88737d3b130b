"""The seven emotion scores from whatever a scorer returned (no ROS, no pandas)."""

from typing import Mapping

import numpy as np

from borfeo_ros.emotions import EMOTIONS

SCORE_COLUMNS = ["score_%s" % e for e in EMOTIONS]


def seven_scores(result):
    """(7 floats in EMOTIONS order, face_found) from a scorer's answer.

    Accepted: a sequence of 7 numbers, a {label: p} mapping, or an object with
    ``.scores`` (and ``.face_found``) such as ``scoring.EmotionResult``.
    Raises ValueError naming what is wrong.
    """
    face = True
    if hasattr(result, "scores"):
        face = bool(getattr(result, "face_found", True))
        result = result.scores
    if isinstance(result, Mapping):
        missing = [e for e in EMOTIONS if e not in result]
        if missing:
            raise ValueError("scorer returned no score for %s" % ", ".join(missing))
        vals = [result[e] for e in EMOTIONS]
    else:
        vals = list(np.asarray(result, dtype=float).ravel())
    if len(vals) != len(EMOTIONS):
        raise ValueError("scorer returned %d scores, expected %d (%s)"
                         % (len(vals), len(EMOTIONS), ", ".join(EMOTIONS)))
    return [float(v) for v in vals], face
