"""The py-feat backend's fail-fast paths, with fake huggingface_hub caches made here.

The real model path (RetinaFace + ResMaskNet through feat.Detectorv1) needs
torchvision and py-feat's other dependencies plus the weights, none of which
this environment has; see docs/scorer.md for what a CI test of it needs.
"""

import os
import sys

import pytest

from borfeo_ros.scoring import BackendUnavailable, MissingDependency, ModelUnavailable, make_backend
from borfeo_ros.scoring import pyfeat_backend as pf

COMMIT = "0123456789abcdef0123456789abcdef01234567"
ALL_FILES = {
    "py-feat/retinaface_r34": ["model.safetensors"],
    "py-feat/resmasknet": ["config.json", "ResMaskNet_Z_resmasking_dropout1_rot30.pth"],
}


def make_cache(root, files, commit=COMMIT, write_ref=True):
    """A huggingface_hub cache layout: models--ORG--NAME/{refs/main, snapshots/<commit>/<file>}."""
    for repo, names in files.items():
        folder = root / ("models--" + repo.replace("/", "--"))
        (folder / "snapshots" / commit).mkdir(parents=True, exist_ok=True)
        if write_ref:
            (folder / "refs").mkdir(exist_ok=True)
            (folder / "refs" / "main").write_text(commit)
        for n in names:
            (folder / "snapshots" / commit / n).write_bytes(b"not really weights")
    return str(root)


@pytest.fixture
def online_env(monkeypatch):
    """HF_HUB_OFFLINE unset for the test and restored afterwards (the backend may set it)."""
    monkeypatch.setenv("HF_HUB_OFFLINE", "")  # records the original value for undo
    monkeypatch.delenv("HF_HUB_OFFLINE")


def _fail(exc_type, **options):
    # Failing fast means: before anything that could touch a hub (the tests
    # check no feat module got imported); the seconds are a benchmark figure.
    with pytest.raises(exc_type) as e:
        make_backend("pyfeat", **options)
    return e.value


def test_empty_cache_fails_fast_and_names_every_file(tmp_path, online_env):
    before = set(sys.modules)
    err = _fail(ModelUnavailable, cache_dir=str(tmp_path))
    msg = str(err)
    for repo, names in ALL_FILES.items():
        for n in names:
            assert "%s/%s" % (repo, n) in msg
    assert "retinaface_r34.safetensors" in msg  # the accepted fallback name
    assert str(tmp_path) in msg and "huggingface-cli download" in msg and "minixception" in msg
    assert len(err.missing) == 3
    assert isinstance(err, BackendUnavailable)
    new = set(sys.modules) - before
    assert not {m for m in new if m.split(".")[0] in ("feat", "huggingface_hub", "torchvision", "xgboost")}


def test_partial_cache_lists_only_what_is_missing(tmp_path, online_env):
    cache = make_cache(tmp_path, {"py-feat/resmasknet": ALL_FILES["py-feat/resmasknet"]})
    err = _fail(ModelUnavailable, cache_dir=cache)
    assert err.missing == ["py-feat/retinaface_r34/model.safetensors or retinaface_r34.safetensors"]


def test_missing_ref_dangling_link_and_wrong_snapshot_count_as_missing(tmp_path, online_env):
    make_cache(tmp_path, {"py-feat/retinaface_r34": ["model.safetensors"]}, write_ref=False)
    make_cache(tmp_path, {"py-feat/resmasknet": ["config.json"]})
    snap = tmp_path / "models--py-feat--resmasknet" / "snapshots" / COMMIT
    os.symlink(str(tmp_path / "blobs-that-do-not-exist"), str(snap / "ResMaskNet_Z_resmasking_dropout1_rot30.pth"))
    err = _fail(ModelUnavailable, cache_dir=str(tmp_path))
    assert len(err.missing) == 2 and "py-feat/resmasknet/config.json" not in err.missing
    (tmp_path / "models--py-feat--resmasknet" / "refs" / "main").write_text("f" * 40)
    err = _fail(ModelUnavailable, cache_dir=str(tmp_path))
    assert len(err.missing) == 3


def test_cached_file_resolution(tmp_path):
    cache = make_cache(tmp_path, {"py-feat/resmasknet": ["config.json"]})
    p = pf.cached_file(cache, "py-feat/resmasknet", "config.json")
    assert p and p.endswith(os.path.join("snapshots", COMMIT, "config.json"))
    assert pf.cached_file(cache, "py-feat/resmasknet", "config.json", revision=COMMIT) == p
    assert pf.cached_file(cache, "py-feat/resmasknet", "nope.json") is None
    assert pf.cached_file(cache, "py-feat/other", "config.json") is None
    assert pf.cache_commit(cache, "py-feat/resmasknet") == COMMIT


def test_fallback_retinaface_name_accepted(tmp_path):
    files = dict(ALL_FILES, **{"py-feat/retinaface_r34": ["retinaface_r34.safetensors"]})
    found, missing = pf.find_weights(make_cache(tmp_path, files))
    assert missing == [] and len(found) == 3


def test_complete_cache_then_missing_dependency_fails_fast(tmp_path, online_env):
    cache = make_cache(tmp_path, ALL_FILES)
    err = _fail(MissingDependency, cache_dir=cache,
                _required_modules=(("borfeo_no_such_module_xyz", "borfeo-no-such-dist"), ("os", "os")))
    assert err.missing == ["borfeo_no_such_module_xyz"]
    assert "borfeo-no-such-dist" in str(err) and "minixception" in str(err)


@pytest.mark.skipif(pf.missing_modules() == [], reason="py-feat's dependencies are installed here")
def test_real_dependency_check_names_what_this_machine_lacks(tmp_path, online_env):
    cache = make_cache(tmp_path, ALL_FILES)
    before = set(sys.modules)
    err = _fail(MissingDependency, cache_dir=cache)
    absent = [m for m, _ in pf.missing_modules()]
    assert err.missing == absent
    if "torchvision" in absent:
        assert "torchvision" in str(err)
    assert "feat" not in (set(sys.modules) - before)


def test_offline_env_var_forces_the_weight_check(tmp_path, monkeypatch):
    monkeypatch.setenv("HF_HUB_OFFLINE", "1")
    err = _fail(ModelUnavailable, cache_dir=str(tmp_path), offline=False)
    assert len(err.missing) == 3


@pytest.mark.skipif(pf.missing_modules() == [], reason="would try a real download")
def test_offline_false_skips_the_weight_check(tmp_path, online_env):
    """offline=False lets py-feat download what is missing: the weight check is skipped (deps still checked)."""
    _fail(MissingDependency, cache_dir=str(tmp_path), offline=False)
    assert "HF_HUB_OFFLINE" not in os.environ


def test_default_cache_is_feats_resources_folder():
    d = pf.default_cache_dir()
    assert d is not None and d.endswith(os.path.join("feat", "resources"))
    assert os.path.isfile(os.path.join(d, "model_list.json"))  # it is py-feat's folder


def test_default_cache_without_weights_fails_fast(online_env):
    if not pf.find_weights(pf.default_cache_dir())[1]:
        pytest.skip("py-feat's own cache has the weights here")
    err = _fail(ModelUnavailable)
    assert pf.default_cache_dir() in str(err)


class _FakeDetector:
    """Stands in for feat.Detectorv1: what PyFeatBackend.score uses of it."""

    device = "cpu"

    def __init__(self, boxes):
        import torch

        self.boxes = torch.tensor(boxes, dtype=torch.float32).reshape(-1, 4)
        self.emotion_detector = self
        self.seen = None

    def detect_faces(self, images, face_size=112, face_detection_threshold=0.5):
        import torch

        assert images.ndim == 3 and images.shape[2] == 3
        n = self.boxes.shape[0]
        faces = torch.arange(n, dtype=torch.float32).reshape(n, 1, 1, 1).expand(n, 3, 224, 224)
        return [{"boxes": self.boxes, "scores": torch.ones(n), "resmasknet_faces": faces}]

    def forward(self, crop):
        import torch

        self.seen = float(crop[0, 0, 0, 0])  # which face's crop reached the emotion model
        logits = torch.zeros(1, 7)
        logits[0, 3] = 5.0
        return logits


def test_score_glue_with_a_fake_detector(tmp_path, monkeypatch, online_env):
    """The code after the checks, with feat.Detectorv1 replaced by a fake (the real one needs torchvision)."""
    import numpy as np

    monkeypatch.setattr(pf, "default_cache_dir", lambda: str(tmp_path))
    monkeypatch.setattr("importlib.metadata.version", lambda dist: "2.1.5")
    cache = make_cache(tmp_path, ALL_FILES)
    fake = _FakeDetector([[10, 10, 50, 50], [100, 20, 260, 200], [0, 0, 5, 5]])
    monkeypatch.setattr(pf.PyFeatBackend, "_build", lambda self, device: fake)
    b = make_backend("pyfeat", cache_dir=cache, _required_modules=())
    assert os.environ.get("HF_HUB_OFFLINE") == "1"
    assert b.version == "py-feat-2.1.5/retinaface_r34@%s/resmasknet@%s" % (COMMIT[:12], COMMIT[:12])
    r = b.score(np.zeros((240, 320, 3), np.uint8))
    assert r.face_found and r.backend == "pyfeat" and r.top() == "happiness"
    assert fake.seen == 1.0  # the largest box's crop
    assert r.face_box == (100, 20, 160, 180)
    assert abs(r.scores.sum() - 1) < 1e-6

    fake.boxes = fake.boxes[:0]
    r = b.score(np.zeros((240, 320, 3), np.uint8))
    assert not r.face_found and not r.scores.any() and "no face" in r.message
    with pytest.raises(ValueError):
        b.score(np.zeros((4, 4), np.float32))

