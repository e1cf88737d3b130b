"""The simulated face: a photorealistic face image for actuator values.

    from borfeo_ros.simface import FaceRenderer
    face = FaceRenderer(robot)              # config/<robot.name>_face.yaml
    bgr = face.render(values, seed=0)

See docs/simface.md. Runtime needs numpy, OpenCV, SciPy, PyYAML and the
files of py-feat (installed --no-deps); mediapipe only to make new twins.
"""

from .config import load_face_config
from .renderer import FaceRenderer

__all__ = ["FaceRenderer", "load_face_config"]
