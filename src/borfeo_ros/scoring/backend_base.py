"""The Backend interface and its errors: a leaf module, so the backends can
import it while the factory (backends.py) imports the backends."""

import abc
from typing import Iterable

import numpy as np

from borfeo_ros.scoring.result import EmotionResult, average_results


class BackendUnavailable(RuntimeError):
    """A backend cannot be built here (missing model files or dependencies)."""


class ModelUnavailable(BackendUnavailable):
    """Model weight files a backend needs are not available locally."""

    def __init__(self, message, missing=()):
        super().__init__(message)
        self.missing = list(missing)


class MissingDependency(BackendUnavailable):
    """Python packages a backend needs are not installed."""

    def __init__(self, message, missing=()):
        super().__init__(message)
        self.missing = list(missing)


class Backend(abc.ABC):
    """An emotion scorer: ``score(bgr)`` -> EmotionResult for one uint8 HxWx3 BGR frame.

    ``score`` returns a no-face result (zeros, ``face_found=False``, a message)
    when no face is found; it raises ValueError only for a malformed image.
    """

    name: str = ""
    version: str = ""

    @abc.abstractmethod
    def score(self, bgr: np.ndarray) -> EmotionResult:
        """The EmotionResult for one uint8 HxWx3 BGR frame."""
        raise NotImplementedError

    def score_frames(self, frames: Iterable[np.ndarray]) -> EmotionResult:
        """Mean over several frames (see average_results)."""
        return average_results([self.score(f) for f in frames])
