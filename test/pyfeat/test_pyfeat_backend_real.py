"""The py-feat backend's REAL loading and inference path, with weights made here.

Run with the py-feat venv (tools/setup_pyfeat.sh), not the main one:

    BORFEO_REQUIRE_PYFEAT=1 .venv-pyfeat/bin/python -m pytest test/pyfeat -q -p no:cacheprovider

py-feat's weights live on the Hugging Face hub, which is unreachable here, so
this test writes its own: it builds the networks from py-feat's own classes
(RetinaFace-R34 and ResMaskNet, randomly initialised), saves them in the
formats and file names Detectorv1 loads, in a huggingface_hub cache layout
(``models--py-feat--NAME/{blobs/<sha256>, refs/main, snapshots/<commit>/<file>
-> ../../blobs/<sha256>}``), and points the backend at it. Nothing of
py-feat's loading code is replaced: ``make_backend("pyfeat", cache_dir=...)``
runs the cache check, sets HF_HUB_OFFLINE=1, imports feat, builds
``feat.Detectorv1`` (which calls ``hf_hub_download`` for every file and
``torch.load`` / ``safetensors.load_file`` / ``load_state_dict(strict)``), and
scores a real photo.

What random weights allow us to assert: the files are found and loaded (the
detector's parameters equal the saved ones), the output is 7 finite
probabilities summing to 1 in project order and equal to what the saved
ResMaskNet computes on py-feat's crop, name/version/load time are recorded,
the model is built once, and no network access is attempted. Whether the
probabilities are *right* needs the real weights.

Outside the py-feat venv (e.g. the main venv, which lacks torchvision & co.)
the module is skipped, unless BORFEO_REQUIRE_PYFEAT=1, which makes a missing
dependency a failure (CI sets it, so a broken install cannot pass as a skip).
"""

import json
import logging
import os
import socket
import sys

import numpy as np
import pytest

from borfeo_ros.emotions import EMOTIONS
from borfeo_ros.scoring import make_backend
from borfeo_ros.scoring import pyfeat_backend as pf

_absent = pf.missing_modules()
if _absent:
    if os.environ.get("BORFEO_REQUIRE_PYFEAT", "").strip() in ("1", "true", "yes"):
        raise ImportError("BORFEO_REQUIRE_PYFEAT=1 but the py-feat backend's dependencies are missing: %s "
                          "(run tools/setup_pyfeat.sh and use .venv-pyfeat/bin/python)"
                          % ", ".join(m for m, _ in _absent))
    pytest.skip("py-feat backend dependencies missing here (%s); run with .venv-pyfeat"
                % ", ".join(m for m, _ in _absent), allow_module_level=True)

import cv2  # noqa: E402
import torch  # noqa: E402
from random_weights import RESMASK_COMMIT, RETINA_COMMIT, write_random_cache  # noqa: E402

FACE_BOX = (156, 149, 238, 238)  # the smile in single_face.jpg (see docs/scorer.md)


@pytest.fixture(scope="module")
def weights(tmp_path_factory):
    """A py-feat weight cache in a temp folder: {"cache", "retinaface", "resmasknet"} (state dicts)."""
    return write_random_cache(str(tmp_path_factory.mktemp("pyfeat-cache")))


# --------------------------------------------------------------------------- guards and spies


class _NetworkAttempt(AssertionError):
    pass


@pytest.fixture
def no_network(monkeypatch):
    """Every way of opening a connection raises and is recorded (and HF_HUB_OFFLINE is restored afterwards)."""
    attempts = []

    def refuse(what):
        def _refuse(*args, **kwargs):
            attempts.append((what, args[1:2] if what == "socket.connect" else args[:1]))
            raise _NetworkAttempt("network access attempted: %s %r" % (what, args[:2]))
        return _refuse

    monkeypatch.setattr(socket.socket, "connect", refuse("socket.connect"))
    monkeypatch.setattr(socket.socket, "connect_ex", refuse("socket.connect_ex"))
    monkeypatch.setattr(socket, "create_connection", refuse("socket.create_connection"))
    monkeypatch.setattr(socket, "getaddrinfo", refuse("socket.getaddrinfo"))
    monkeypatch.setenv("HF_HUB_OFFLINE", "")  # recorded for undo; the backend sets it
    monkeypatch.delenv("HF_HUB_OFFLINE")
    return attempts


@pytest.fixture
def spies(monkeypatch):
    """Count real Detectorv1 constructions and record every hf_hub_download (nothing is replaced)."""
    import feat.detector as feat_detector
    import huggingface_hub

    record = {"builds": 0, "downloads": []}
    real_init = feat_detector.Detectorv1.__init__

    def counting_init(self, *args, **kwargs):
        record["builds"] += 1
        return real_init(self, *args, **kwargs)

    def spy(fn):
        def _spy(*args, **kwargs):
            path = fn(*args, **kwargs)
            record["downloads"].append((kwargs.get("repo_id"), kwargs.get("filename"), kwargs.get("cache_dir"), path))
            return path
        return _spy

    monkeypatch.setattr(feat_detector.Detectorv1, "__init__", counting_init)
    # detector.py imported the name; feat.utils' fallback helper (RetinaFace) imports it from huggingface_hub.
    monkeypatch.setattr(feat_detector, "hf_hub_download", spy(feat_detector.hf_hub_download))
    monkeypatch.setattr(huggingface_hub, "hf_hub_download", spy(huggingface_hub.hf_hub_download))
    return record


def _photo():
    from borfeo_ros.scoring.samples import sample_photo

    img = cv2.imread(sample_photo("single_face.jpg"))
    assert img is not None and img.ndim == 3
    return img


def _assert_probabilities(r):
    assert r.scores.shape == (len(EMOTIONS),) == (7,)
    assert r.scores.dtype == np.float64
    assert np.all(np.isfinite(r.scores)) and np.all(r.scores >= 0) and np.all(r.scores <= 1)
    assert abs(float(r.scores.sum()) - 1.0) < 1e-6
    assert list(r.as_dict()) == list(EMOTIONS)


def _expected_from_saved_resmasknet(state, bgr, box):
    """What the SAVED weights compute on py-feat's 224x224 ResMaskNet crop of ``box`` (x, y, w, h)."""
    import torch.nn as nn
    from feat.emo_detectors.ResMaskNet.resmasknet_test import ResMasking
    from feat.utils.image_operations import convert_image_to_tensor, extract_face_from_bbox_torch

    net = ResMasking("", in_channels=3)
    net.fc = nn.Sequential(nn.Dropout(0.4), nn.Linear(512, 7))
    net.load_state_dict(state)
    net.eval()
    x, y, w, h = box
    frames = convert_image_to_tensor(np.ascontiguousarray(bgr), img_type="float32") / 255.0
    crop, _ = extract_face_from_bbox_torch(frames, torch.tensor([[x, y, x + w, y + h]], dtype=torch.float32),
                                           expand_bbox=1.1, face_size=224)
    with torch.inference_mode():
        return torch.softmax(net(crop), 1)[0].double().numpy()


# --------------------------------------------------------------------------- the tests


def test_real_detector_loads_the_cache_and_scores_a_photo(weights, no_network, spies, caplog):
    cache = weights["cache"]
    caplog.set_level(logging.INFO, logger=pf.__name__)
    assert "feat.detector" in sys.modules  # imported by the spies fixture: the env var must still be honoured

    b = make_backend("pyfeat", cache_dir=cache, offline=True, face_box=FACE_BOX, num_threads=1)

    # offline, and nothing tried the network
    assert os.environ.get("HF_HUB_OFFLINE") == "1"
    import huggingface_hub.constants as hf_constants
    assert hf_constants.HF_HUB_OFFLINE is True
    assert no_network == []

    # one real Detectorv1, with only the face and emotion models
    assert spies["builds"] == 1
    det = b.detector
    assert type(det).__name__ == "Detectorv1"
    assert det.info["face_model"] == "retinaface" and det.info["emotion_model"] == "resmasknet"
    for off in ("landmark_model", "au_model", "identity_model", "gaze_model"):
        assert det.info[off] is None, off
    assert det.landmark_detector is None and det.au_detector is None and det.gaze_detector is None

    # every file came from our cache, through hf_hub_download
    got = {(repo, name) for repo, name, _, _ in spies["downloads"]}
    assert got == {("py-feat/retinaface_r34", "model.safetensors"), ("py-feat/resmasknet", "config.json"),
                   ("py-feat/resmasknet", "ResMaskNet_Z_resmasking_dropout1_rot30.pth")}, got
    for repo, name, cache_dir, path in spies["downloads"]:
        assert cache_dir == cache
        assert os.path.realpath(path).startswith(os.path.realpath(cache) + os.sep), path
        commit = RETINA_COMMIT if repo.endswith("retinaface_r34") else RESMASK_COMMIT
        assert path.endswith(os.path.join("snapshots", commit, name)), path

    # ... and is what the networks now hold (strict loads of the saved tensors)
    for name, saved in (("retinaface", det.facepose_detector.net.state_dict()),
                        ("resmasknet", det.emotion_detector.state_dict())):
        want = weights[name]
        assert set(saved) == set(want), name
        bad = [k for k in want if not torch.equal(saved[k].cpu(), want[k])]
        assert not bad, "%s: %d tensors differ from the saved file, e.g. %s" % (name, len(bad), bad[:3])
    assert not det.emotion_detector.training and not det.facepose_detector.net.training

    # name, version, load time
    assert b.name == "pyfeat"
    assert b.version == "py-feat-2.1.5/retinaface_r34@%s/resmasknet@%s" % (RETINA_COMMIT[:12], RESMASK_COMMIT[:12])
    assert 0 < b.load_seconds < 300
    loaded = [rec.getMessage() for rec in caplog.records if "model loaded" in rec.getMessage()]
    assert len(loaded) == 1 and b.version in loaded[0] and "%.2f s" % b.load_seconds in loaded[0], loaded

    # inference on a real photo with the fixed box
    img = _photo()
    r = b.score(img)
    _assert_probabilities(r)
    assert r.face_found and r.backend == "pyfeat" and r.version == b.version and r.message == ""
    assert r.face_box == FACE_BOX
    want = _expected_from_saved_resmasknet(weights["resmasknet"], img, FACE_BOX)
    np.testing.assert_allclose(r.scores, want, rtol=0, atol=1e-5)

    # again: same model object, no rebuild, same (deterministic: eval mode) answer, still offline
    r2 = b.score(img.copy())
    assert spies["builds"] == 1 and b.detector is det
    np.testing.assert_allclose(r2.scores, r.scores, rtol=0, atol=1e-6)
    mean = b.score_frames([img, img])
    assert mean.face_found and abs(float(mean.scores.sum()) - 1) < 1e-6
    assert spies["builds"] == 1
    assert no_network == []

    # a box outside the frame is a no-face result, not an error
    far = make_backend("pyfeat", cache_dir=cache, offline=True, face_box=(5000, 5000, 50, 50))
    out = far.score(img)
    assert not out.face_found and not out.scores.any() and "outside" in out.message
    assert no_network == []


def test_real_detector_path_finds_the_largest_face(weights, no_network, spies):
    """Without face_box: RetinaFace runs (forward, anchor decode, batched NMS, threshold), then the crop."""
    b = make_backend("pyfeat", cache_dir=weights["cache"], offline=True, num_threads=1)
    img = _photo()
    r = b.score(img)
    _assert_probabilities(r)
    assert r.face_found and r.message == ""
    h, w = img.shape[:2]
    x, y, bw, bh = r.face_box
    assert 0 <= x < w and 0 <= y < h and 0 < bw <= w - x and 0 < bh <= h - y
    # The crafted heads make every coarse anchor a face with the anchor as its box,
    # so the detections are 256/512 px squares and the largest is a 512 px one:
    # py-feat's own detect_faces agrees, and its crop of that box is what was scored.
    faces = b.detector.detect_faces(img, face_size=112, face_detection_threshold=0.5)[0]
    boxes = faces["boxes"]
    assert boxes.shape[0] > 1 and bool(torch.isfinite(boxes).all())
    sides = boxes[:, 2] - boxes[:, 0]
    assert torch.allclose(sides, boxes[:, 3] - boxes[:, 1], atol=1e-3)
    assert {round(float(v)) for v in sides} == {256, 512}
    i = int(torch.argmax(sides * (boxes[:, 3] - boxes[:, 1])))
    x1, y1, x2, y2 = (float(v) for v in boxes[i])
    assert round(x2 - x1) == 512
    from borfeo_ros.scoring.face_detect import clip_box
    assert r.face_box == clip_box((int(round(x1)), int(round(y1)), int(round(x2 - x1)), int(round(y2 - y1))),
                                  img.shape)
    with torch.inference_mode():
        want = torch.softmax(b.detector.emotion_detector(faces["resmasknet_faces"][i:i + 1]), 1)[0].double().numpy()
    np.testing.assert_allclose(r.scores, want, rtol=0, atol=1e-5)

    # a gray frame of the camera's size goes through the same path
    frame = np.full((480, 640, 3), 127, np.uint8)
    _assert_probabilities(b.score(frame))
    assert spies["builds"] == 1 and no_network == []


def test_missing_file_in_a_real_install_fails_fast_without_importing_feat(weights, tmp_path, no_network):
    """With everything installed, a cache lacking one file still fails in the check, before feat is built."""
    import shutil

    from borfeo_ros.scoring import ModelUnavailable

    cache = str(tmp_path / "partial")
    shutil.copytree(weights["cache"], cache, symlinks=True)
    snap = os.path.join(cache, "models--py-feat--resmasknet", "snapshots", RESMASK_COMMIT)
    os.remove(os.path.join(snap, "ResMaskNet_Z_resmasking_dropout1_rot30.pth"))
    with pytest.raises(ModelUnavailable) as e:
        make_backend("pyfeat", cache_dir=cache, offline=True)
    assert e.value.missing == ["py-feat/resmasknet/ResMaskNet_Z_resmasking_dropout1_rot30.pth"]
    assert no_network == []


_FRESH_PROCESS = r"""
import json, os, socket, sys
attempts = []
def refuse(*args, **kwargs):
    attempts.append(repr(args[:2]))
    raise OSError("network access attempted")
socket.socket.connect = socket.socket.connect_ex = refuse
socket.create_connection = socket.getaddrinfo = refuse
assert "HF_HUB_OFFLINE" not in os.environ
import cv2
from borfeo_ros.scoring import make_backend
before = sorted(m for m in sys.modules if m.split(".")[0] in ("feat", "huggingface_hub", "torchvision"))
b = make_backend("pyfeat", cache_dir=sys.argv[1], face_box=json.loads(sys.argv[3]))  # offline by default
r = b.score(cv2.imread(sys.argv[2]))
print(json.dumps({"before": before, "env": os.environ.get("HF_HUB_OFFLINE"), "scores": r.scores.tolist(),
                  "version": b.version, "load_seconds": b.load_seconds, "attempts": attempts}))
"""


def test_fresh_process_in_production_order(weights):
    """As a node would: HF_HUB_OFFLINE unset and feat not yet imported when make_backend is called."""
    import subprocess

    from borfeo_ros.scoring.samples import sample_photo

    env = {k: v for k, v in os.environ.items() if k not in ("HF_HUB_OFFLINE", "TRANSFORMERS_OFFLINE")}
    src = os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))), "src")
    env["PYTHONPATH"] = src + os.pathsep + env.get("PYTHONPATH", "")
    photo = sample_photo("single_face.jpg")
    out = subprocess.run([sys.executable, "-c", _FRESH_PROCESS, weights["cache"], photo, json.dumps(FACE_BOX)],
                         env=env, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-3000:]
    got = json.loads(out.stdout.strip().splitlines()[-1])
    assert got["before"] == [] and got["env"] == "1" and got["attempts"] == []
    assert got["version"].startswith("py-feat-2.1.5/retinaface_r34@111111111111/") and got["load_seconds"] > 0
    want = _expected_from_saved_resmasknet(weights["resmasknet"], cv2.imread(photo), FACE_BOX)
    np.testing.assert_allclose(got["scores"], want, rtol=0, atol=1e-5)
