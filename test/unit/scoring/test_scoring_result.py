"""EmotionResult, average_results and the backend factory."""

import os
import subprocess
import sys

import numpy as np
import pytest

from borfeo_ros.emotions import EMOTIONS
from borfeo_ros.scoring import BACKEND_NAMES, Backend, EmotionResult, average_results, make_backend
from borfeo_ros.scoring.result import no_face_result


def _r(scores, found=True, box=(1, 2, 3, 4), backend="b", version="v"):
    return EmotionResult(scores=np.asarray(scores, float), face_found=found, face_box=box if found else None,
                         backend=backend, version=version)


def test_average_uses_only_frames_with_a_face():
    a = _r([1, 0, 0, 0, 0, 0, 0])
    b = _r([0, 0, 0, 1, 0, 0, 0], box=(5, 6, 7, 8))
    none = no_face_result("b", "v")
    m = average_results([a, none, b, none])
    assert m.face_found
    np.testing.assert_allclose(m.scores, [0.5, 0, 0, 0.5, 0, 0, 0])
    assert m.face_box == (5, 6, 7, 8)
    assert "2 of 4" in m.message
    assert (m.backend, m.version) == ("b", "v")


def test_average_of_no_faces_is_zeros():
    m = average_results([no_face_result("b", "v"), no_face_result("b", "v")])
    assert not m.face_found and m.face_box is None
    assert m.scores.shape == (7,) and not m.scores.any()
    assert "no face" in m.message
    assert m.message == "no face in any of 2 frames"
    # A frame that says why (a locked box's check) keeps its reason in the average.
    why = no_face_result("b", "v", "the locked face box has 0.03 of the neutral face's contrast")
    m = average_results([why, no_face_result("b", "v"), why])
    assert m.message == "no face in any of 3 frames (the locked face box has 0.03 of the neutral face's contrast)"


def test_average_rejects_empty_and_mixed_backends():
    with pytest.raises(ValueError):
        average_results([])
    with pytest.raises(ValueError, match="different backends"):
        average_results([_r(np.ones(7) / 7), _r(np.ones(7) / 7, version="other")])


def test_result_helpers():
    r = _r([0.1, 0, 0, 0.6, 0.3, 0, 0])
    assert r.top() == "happiness"
    assert list(r.as_dict()) == list(EMOTIONS)
    assert no_face_result("b", "v").top() is None


def test_factory_names_and_unknown_name():
    assert BACKEND_NAMES == ("minixception", "pyfeat")
    with pytest.raises(ValueError) as e:
        make_backend("deepface")
    assert "minixception" in str(e.value) and "pyfeat" in str(e.value) and "deepface" in str(e.value)


def test_factory_default_is_minixception():
    b = make_backend()
    assert isinstance(b, Backend) and b.name == "minixception"
    with pytest.raises(TypeError):
        make_backend("minixception", no_such_option=1)


def _env():
    return dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in sys.path if p))


def test_package_imports_without_ros_or_torch():
    """The core must not import rospy; importing the package must stay cheap (no torch)."""
    code = ("import sys; import borfeo_ros.scoring, borfeo_ros.scoring.image_codec, borfeo_ros.scoring.face_detect; "
            "bad = [m for m in ('rospy', 'torch', 'feat', 'fer', 'tensorflow') if m in sys.modules]; "
            "print(bad); sys.exit(1 if bad else 0)")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=_env())
    assert res.returncode == 0, res.stdout + res.stderr


def test_minixception_backend_does_not_import_rospy_fer_or_tensorflow():
    code = ("import sys; from borfeo_ros.scoring import make_backend; make_backend('minixception'); "
            "bad = [m for m in ('rospy', 'fer', 'tensorflow', 'feat') if m in sys.modules]; "
            "print(bad); sys.exit(1 if bad else 0)")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=_env())
    assert res.returncode == 0, res.stdout + res.stderr
