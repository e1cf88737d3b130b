"""The simulated face's parts: response curve, mesh model, warp, calibration, twin."""
import os
import sys

import numpy as np
import pytest

from borfeo_ros.robot.robot_file import load_robot
from borfeo_ros.simface import calibration, load_face_config, topology, twin
from borfeo_ros.simface.actuation import response_curve
from borfeo_ros.simface.mesh_model import (
    DEFAULT_MODEL,
    AUMeshModel,
    canonical_au,
    load_tessellation,
    resolve_model_path,
)
from borfeo_ros.simface.warp import PiecewiseAffineWarp, affine_dst_to_src
from helpers import NIKOLA, REPO

CHECKER = os.path.join(REPO, "data", "faces", "calibration", "nikola-checker-poses.csv")


@pytest.fixture(scope="module")
def robot():
    return load_robot(NIKOLA)


def test_response_curve_dead_zone_and_saturation():
    u = np.linspace(0, 1, 101)
    r = response_curve(u, 0.1, 0.8)
    assert (r[u <= 0.1] == 0).all() and (r[u >= 0.8] == 1).all()
    assert (np.diff(r) >= 0).all()


def test_canonical_au_names():
    assert canonical_au("AU1") == "AU01" and canonical_au("au12") == "AU12" and canonical_au("AU43") == "AU43"


def test_mesh_model_maps_missing_aus_and_splits_sides():
    cfg = load_face_config({})["mesh"]
    tri = load_tessellation()
    m = AUMeshModel(resolve_model_path(DEFAULT_MODEL), cfg, tri[topology.skin_triangles(tri)])
    assert m.inputs({"AU16": 1.0})[m.model_aus.index("AU25")] > 0      # no AU16 row: mapped
    assert not m.inputs({"AU99": 1.0}).any()                             # unknown: nothing
    d = m.displacement({"AU12": 1.0}, {})
    left, right = 291, 61
    assert np.linalg.norm(d[left]) > 1.0 and np.linalg.norm(d[right]) < 0.05 * np.linalg.norm(d[left])
    assert not m.displacement({}, {}).any()


def test_warp_identity_and_translation():
    img = (np.arange(60 * 80 * 3) % 251).astype(np.uint8).reshape(60, 80, 3)
    pts = np.array([[-1, -1], [80, -1], [80, 60], [-1, 60], [40, 30]], dtype=float)
    tri = np.array([[0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4]])
    w = PiecewiseAffineWarp(pts, tri, 80, 60)
    assert np.array_equal(w.warp(img, pts), img)
    moved = pts.copy()
    moved[4] += (3.0, 0.0)
    out = w.warp(img, moved)
    assert out.shape == img.shape and not np.array_equal(out, img)


def test_affine_of_a_folded_triangle_is_a_translation():
    src = np.array([[[0, 0], [10, 0], [0, 10]]], dtype=float)
    dst = np.array([[[0, 0], [0, 10], [10, 0]]], dtype=float)     # mirrored
    coeffs, _ = affine_dst_to_src(dst, src)
    assert np.allclose(coeffs[0, [0, 1, 3, 4]], [1, 0, 0, 1])


def test_calibrated_gains_are_sane(robot):
    cfg = load_face_config(None, robot)
    gains = cfg["actuation"]["gains"]
    facial = [a for a in robot.axes if a.au]
    assert {a.id for a in facial} <= set(gains)
    for axis in facial:
        for au, g in gains[axis.id].items():
            assert 0.0 <= g <= 1.0, (axis.id, au, g)
        assert gains[axis.id][axis.au] >= calibration.min_gain(cfg["calibration_setup"], axis, axis.au) - 1e-9
        assert gains[axis.id][axis.au] >= 0.15 - 1e-9
    for left, right in robot.mirrors:
        if left in gains:
            assert gains[left] == gains[right]
    resp = cfg["actuation"]["response"]
    assert 0.0 <= resp["dead_zone"] < resp["saturation"] <= 1.0
    assert cfg["calibration"]["n_poses"] == 14


@pytest.mark.skipif(not os.path.isfile(CHECKER), reason="checker poses not in the tree")
def test_calibration_recovers_known_gains(robot):
    """Synthetic measurements from known gains come back out of the fit."""
    names, values, _ = calibration.load_poses(CHECKER, robot.n_axes)
    setup = {"prior_gain": 0.3, "prior_sd": 10.0, "noise_sd": 0.1, "fit_response": False,
             "max_gain": 1.0, "f_scale": 1.0}
    problem = calibration.Problem(robot, setup, {"response": {"dead_zone": 0.05, "saturation": 0.95}})
    rng = np.random.default_rng(0)
    truth = rng.uniform(0.1, 0.6, len(problem.group_keys))
    pred = problem.predict(values, truth, 0.05, 0.95)
    measured = {}
    for k, au in enumerate(problem.model.aus):
        measured[au] = 5.0 * (pred[:, k] + 0.1)          # OpenFace-like, with a baseline
    result = calibration.fit(robot, values, measured, setup,
                             {"response": {"dead_zone": 0.05, "saturation": 0.95}})
    fitted = result["problem"].predict(values, result["group_gains"], 0.05, 0.95)
    assert np.abs(fitted - pred).max() < 0.02
    assert np.allclose(result["intercepts"], 0.1, atol=0.02)


@pytest.mark.skipif(not os.path.isfile(CHECKER), reason="checker poses not in the tree")
def test_calibration_report_runs(robot):
    cfg = load_face_config(None, robot)
    names, values, measured = calibration.load_poses(CHECKER, robot.n_axes)
    setup = dict(cfg["calibration_setup"])
    result = calibration.fit(robot, values, measured, setup, {"response": cfg["actuation"]["response"]})
    assert result["success"]
    assert "AU26" in result["aus"] and "AU43" in result["aus"]         # AU43 measured as AU45


def test_twin_without_mediapipe_fails_clearly(monkeypatch, tmp_path, capsys):
    monkeypatch.setitem(sys.modules, "mediapipe", None)     # import mediapipe -> ImportError
    photo = os.path.join(REPO, "data", "faces", "grace_hopper", "face.png")
    assert twin.main([photo, str(tmp_path / "out")]) == 2
    assert "needs mediapipe" in capsys.readouterr().err


def test_shipped_face_folder_is_complete():
    folder = os.path.join(REPO, "data", "faces", "grace_hopper")
    for name in ("face.png", "landmarks.npy", "landmarks.csv", "face.yaml", "LICENSE", "README.md"):
        assert os.path.isfile(os.path.join(folder, name)), name
    lm = np.load(os.path.join(folder, "landmarks.npy"))
    assert lm.shape == (478, 3)
    assert np.allclose(np.loadtxt(os.path.join(folder, "landmarks.csv"), delimiter=",", skiprows=1), lm, atol=1e-2)


def test_twin_from_a_real_photo_renders(robot, tmp_path):
    """The twin tool on a real photo (py-feat's sample), then the twin is rendered."""
    import cv2

    from borfeo_ros.simface import FaceRenderer

    out = tmp_path / "twin"
    from borfeo_ros.scoring.samples import sample_photo
    twin.make_twin(sample_photo("single_face.jpg"), str(out), source="py-feat sample")
    assert (out / "face.yaml").is_file()
    lm = np.load(out / "landmarks.npy")
    assert lm.shape[0] == 478 and np.isfinite(lm).all()
    face = FaceRenderer(robot, {"base_face": str(out)})
    neutral = face.render(robot.neutral, seed=0)
    assert neutral.shape == (480, 640, 3)
    base = cv2.imread(str(out / "face.png"))
    assert np.abs(neutral.astype(int) - base.astype(int)).mean() < 3.0
    smile = list(robot.neutral)
    smile[17] = smile[21] = 255
    assert np.abs(face.render(smile, seed=0).astype(int) - neutral.astype(int)).mean() > 0.2
