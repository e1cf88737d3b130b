"""ROS-free emotion scoring of camera frames (see docs/scorer.md).

Importing this package is cheap: torch and the models load only when a
backend is built with ``make_backend``.
"""

from borfeo_ros.scoring.backends import (  # noqa: F401
    BACKEND_NAMES,
    DEFAULT_BACKEND,
    Backend,
    BackendUnavailable,
    MissingDependency,
    ModelUnavailable,
    make_backend,
)
from borfeo_ros.scoring.image_codec import ImageDecodeError, decode_image  # noqa: F401
from borfeo_ros.scoring.result import EmotionResult, average_results  # noqa: F401

__all__ = [
    "BACKEND_NAMES",
    "DEFAULT_BACKEND",
    "Backend",
    "BackendUnavailable",
    "EmotionResult",
    "ImageDecodeError",
    "MissingDependency",
    "ModelUnavailable",
    "average_results",
    "decode_image",
    "make_backend",
]
