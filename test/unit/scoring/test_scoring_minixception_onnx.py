"""The mini-Xception on OpenCV's dnn module (the default runtime) against the PyTorch port.

The PyTorch port is the reference (test_scoring_minixception.py checks it
against the original Keras and TFLite models). The ONNX graph built from the
same hdf5 must give the same probabilities to 1e-5: on the reference crops,
on every real photo through the whole backend (detection + crop + network),
and on frames of a real video. A graph with TF's "same" padding on the wrong
side, or a wrong BatchNorm epsilon, fails by far more.
"""

import json
import os
import subprocess
import sys

import cv2
import numpy as np
import pytest

import borfeo_ros.scoring.minixception_onnx as mo
import borfeo_ros.scoring.minixception_weights as mw
from borfeo_ros.scoring import make_backend
from borfeo_ros.scoring.minixception import make_runner
from borfeo_ros.scoring.samples import sample_photo

FIXTURES = os.path.join(os.path.dirname(__file__), "..", "..", "fixtures", "scoring")
REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
P_TOL, LOGIT_TOL = 1e-5, 1e-4
PHOTOS = ["0-f15-hao-ph.jpg", "single_face.jpg", "0-f1-su-ph.jpg", "free-mountain-vector-01.jpg"]


@pytest.fixture(scope="module")
def ref():
    with open(os.path.join(FIXTURES, "reference_outputs.json")) as f:
        doc = json.load(f)
    doc["crops"] = np.load(os.path.join(FIXTURES, "reference_inputs.npz"))["crops"]
    return doc


@pytest.fixture(scope="module")
def runners():
    path = mw.default_weights_path()
    return make_runner("opencv", path), make_runner("torch", path)


def test_the_opencv_graph_matches_the_torch_port_and_keras(runners, ref):
    cv_net, torch_net = runners
    x = mw.preprocess(ref["crops"])
    p_cv, l_cv = cv_net.run(x)
    p_t, l_t = torch_net.run(x)
    assert p_cv.shape == (len(ref["crops"]), 7)
    assert np.abs(p_cv - p_t).max() <= P_TOL and np.abs(l_cv - l_t).max() <= LOGIT_TOL
    assert np.abs(p_cv - np.array(ref["keras_float_probs"])).max() <= P_TOL
    assert np.abs(l_cv - np.array(ref["keras_float_logits"])).max() <= LOGIT_TOL


def test_real_photos_score_the_same_on_both_runtimes():
    cv_b = make_backend("minixception")
    torch_b = make_backend("minixception", runtime="torch")
    assert (cv_b.runtime, torch_b.runtime) == ("opencv", "torch")
    faces = 0
    for name in PHOTOS:
        img = cv2.imread(sample_photo(name))
        a, b = cv_b.score(img), torch_b.score(img)
        assert (a.face_found, a.face_box) == (b.face_found, b.face_box), name
        assert np.abs(a.scores - b.scores).max() <= P_TOL, name
        faces += a.face_found
    assert faces == 3  # the landscape has none


def test_video_frames_score_the_same_on_both_runtimes():
    cap = cv2.VideoCapture(os.path.join(REPO, ".cache", "test_media", "single_face.mp4"))
    frames = []
    while len(frames) < 8:
        ok, frame = cap.read()
        if not ok:
            break
        frames.append(frame)
    cap.release()
    assert len(frames) == 8, "single_face.mp4 missing or short (run tools/setup.sh)"
    cv_b = make_backend("minixception")
    torch_b = make_backend("minixception", runtime="torch")
    for frame in frames:
        a, b = cv_b.score(frame), torch_b.score(frame)
        assert a.face_found and a.face_box == b.face_box
        assert np.abs(a.scores - b.scores).max() <= P_TOL


def test_padding_on_the_wrong_side_is_caught(runners, ref, monkeypatch):
    good = mo.tf_same_pads
    monkeypatch.setattr(mo, "tf_same_pads", lambda size, k, s: good(size, k, s)[::-1])
    bad = mo.OnnxMiniXception()
    x = mw.preprocess(ref["crops"])
    assert np.abs(bad.predict(x) - runners[1].predict(x)).max() > 100 * P_TOL


def test_a_wrong_batchnorm_epsilon_is_caught(runners, ref):
    def torch_default_eps(path):
        w, eps = mw.read_keras_h5(path)
        return w, {k: 1e-5 for k in eps}

    x = mw.preprocess(ref["crops"])
    graph = mo.build_onnx(mw.folded_layers(mw.default_weights_path(), read=torch_default_eps))
    net = cv2.dnn.readNetFromONNX(np.frombuffer(graph.SerializeToString(), np.uint8))
    net.setInput(x)
    assert np.abs(net.forward("probs") - runners[1].predict(x)).max() > 100 * P_TOL


def test_the_default_runtime_needs_no_torch():
    code = ("import sys; from borfeo_ros.scoring import make_backend; b = make_backend('minixception'); "
            "print(b.runtime, 'torch' in sys.modules)")
    done = subprocess.run([sys.executable, "-c", code], stdout=subprocess.PIPE, universal_newlines=True,
                          env=dict(os.environ, PYTHONPATH=os.path.join(REPO, "src")), timeout=120)
    assert done.stdout.split() == ["opencv", "False"]


def test_an_unknown_runtime_is_refused():
    with pytest.raises(ValueError, match="runtime must be one of opencv, torch"):
        make_backend("minixception", runtime="tflite")
