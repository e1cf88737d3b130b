"""The Backend interface and the factory that builds a backend by name."""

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
        raise NotImplementedError

    def score_frames(self, frames: Iterable[np.ndarray]) -> EmotionResult:
        """Mean over several frames (see average_results)."""
        return average_results([self.score(f) for f in frames])


def _make_minixception(**options):
    from borfeo_ros.scoring.minixception import MiniXceptionBackend
    return MiniXceptionBackend(**options)


def _make_pyfeat(**options):
    from borfeo_ros.scoring.pyfeat_backend import PyFeatBackend
    return PyFeatBackend(**options)


_FACTORIES = {
    "minixception": _make_minixception,
    "pyfeat": _make_pyfeat,
}
BACKEND_NAMES = tuple(_FACTORIES)
DEFAULT_BACKEND = "minixception"


def make_backend(name: str = DEFAULT_BACKEND, **options) -> Backend:
    """Build the backend called ``name`` ("minixception", the default, or "pyfeat").

    Options go to the backend's constructor (see docs/scorer.md). An unknown
    name raises ValueError listing the known ones; a backend that cannot run
    here raises BackendUnavailable (ModelUnavailable / MissingDependency).
    """
    key = (name or DEFAULT_BACKEND).strip().lower() if isinstance(name, str) else name
    if key not in _FACTORIES:
        raise ValueError("unknown scoring backend %r; available: %s" % (name, ", ".join(BACKEND_NAMES)))
    return _FACTORIES[key](**options)
