"""The simulated face: determinism, neutral = photo, AUs move the right
landmarks on the right side, invalid vectors refused, any robot file works."""
import os

import numpy as np
import pytest
import yaml

from borfeo_ros.robot.expressions import ExpressionLibrary
from borfeo_ros.robot.robot_file import load_robot
from borfeo_ros.simface import FaceRenderer, load_face_config, topology
from helpers import EXPRESSIONS, NIKOLA

RIGHT_CORNER, LEFT_CORNER = topology.OUTER_LIP_CORNER_RIGHT, topology.OUTER_LIP_CORNER_LEFT


@pytest.fixture(scope="module")
def robot():
    return load_robot(NIKOLA)


@pytest.fixture(scope="module")
def face(robot):
    return FaceRenderer(robot)


@pytest.fixture(scope="module")
def library(robot):
    return ExpressionLibrary(robot, EXPRESSIONS)


def with_axes(robot, **axes):
    v = list(robot.neutral)
    for key, value in axes.items():
        v[int(key[1:]) - 1] = value
    return v


def test_default_face_file_is_found_and_checked(robot):
    cfg = load_face_config(None, robot)
    assert cfg["robot"] == "nikola"
    assert os.path.isdir(os.path.join(os.path.dirname(cfg["_source"]), "..", cfg["base_face"]))


def test_render_shape_and_type(face, robot):
    img = face.render(robot.neutral)
    assert img.shape == (480, 640, 3) and img.dtype == np.uint8


def test_neutral_renders_the_base_photo(face, robot):
    img = face.render(robot.neutral, seed=0)
    diff = np.abs(img.astype(int) - face.face.image.astype(int))
    assert diff.mean() < 0.5 and diff.max() <= 2


def test_neutral_landmarks_are_the_photo_landmarks(face, robot):
    assert np.allclose(face.landmarks(robot.neutral), face.face.landmarks[:, :2], atol=1e-6)


def test_deterministic_for_a_seed(robot):
    noisy = FaceRenderer(robot, noise=4.0, lighting_jitter=1.0, head_motion=1.0)
    v = with_axes(robot, x18=200, x22=200, x32=100)
    a, b = noisy.render(v, seed=7), noisy.render(v, seed=7)
    c = noisy.render(v, seed=8)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)


def test_lip_corner_pullers_lift_both_mouth_corners(face, robot):
    rest = face.landmarks(robot.neutral)
    smile = face.landmarks(with_axes(robot, x18=255, x22=255))
    lift = rest[[RIGHT_CORNER, LEFT_CORNER], 1] - smile[[RIGHT_CORNER, LEFT_CORNER], 1]
    assert (lift > 1.0).all(), lift            # image y grows downwards
    # and they pull outwards
    assert smile[RIGHT_CORNER, 0] < rest[RIGHT_CORNER, 0]
    assert smile[LEFT_CORNER, 0] > rest[LEFT_CORNER, 0]


def test_asymmetric_command_moves_one_side_only(face, robot):
    rest = face.landmarks(robot.neutral)
    left = face.landmarks(with_axes(robot, x18=255))       # the robot's left lip corner
    moved = np.linalg.norm(left - rest, axis=1)
    # the face's left mouth corner (image right, unmirrored camera) moves ...
    assert rest[LEFT_CORNER, 0] > rest[RIGHT_CORNER, 0]
    assert left[LEFT_CORNER, 1] < rest[LEFT_CORNER, 1] - 1.0
    # ... the right one (nearly) does not
    assert moved[RIGHT_CORNER] < 0.1 * moved[LEFT_CORNER]
    aus = face.action_units(with_axes(robot, x18=255))
    assert aus["L"]["AU12"] > 0.1 and aus["R"]["AU12"] == 0.0


def test_action_units_dict(face, robot, library):
    aus = face.action_units(library.get("prototype_happiness"))
    assert set(aus) == {"L", "R"}
    for side in aus.values():
        assert all(0.0 <= v <= 1.0 for v in side.values())
    assert aus["L"]["AU12"] > 0.2 and aus["L"]["AU6"] > 0.1
    neutral = face.action_units(robot.neutral)
    assert all(v == 0.0 for side in neutral.values() for v in side.values())


def test_upper_lids_close_above_neutral_and_open_wide_below(face, robot):
    aus = face.action_units(with_axes(robot, x1=255, x2=255))
    assert aus["L"]["AU43"] > 0.1 and aus["L"]["AU5"] == 0.0
    aus = face.action_units(with_axes(robot, x1=0, x2=0))
    assert aus["L"]["AU5"] > 0.1 and aus["L"]["AU43"] == 0.0
    rest = face.landmarks(robot.neutral)
    closed = face.landmarks(with_axes(robot, x1=255, x2=255))
    wide = face.landmarks(with_axes(robot, x1=0, x2=0))

    def gap(p):
        return p[145, 1] - p[159, 1]           # lower minus upper lid, right eye
    assert gap(closed) < 0.6 * gap(rest) and gap(wide) > gap(rest) + 1.0
    assert gap(closed) >= -1e-6                 # lids meet, never cross


def test_jaw_drop_opens_the_mouth_and_paints_it(face, robot):
    rest = face.landmarks(robot.neutral)
    open_ = face.landmarks(with_axes(robot, x32=255))
    assert open_[14, 1] - open_[13, 1] > rest[14, 1] - rest[13, 1] + 4.0
    img = face.render(with_axes(robot, x32=255), seed=0).astype(int)
    mid = ((open_[13] + open_[14]) / 2).round().astype(int)
    inside = img[mid[1] - 1:mid[1] + 2, mid[0] - 1:mid[0] + 2].reshape(-1, 3).mean(axis=0)
    assert inside.max() > 30                    # not a black hole
    assert inside[2] > inside[0]                # red-brown or teeth, not blue


@pytest.mark.parametrize("bad, words", [
    ([86] * 34, "expected 35 values"),
    (None, "x1"),
    ([300] + [0] * 34, "outside"),
    ([-1] + [0] * 34, "outside"),
    ([86.5] + [0] * 34, "not an integer"),
    (["a"] + [0] * 34, "not an integer"),
])
def test_invalid_vectors_are_refused(face, robot, bad, words):
    if bad is None:
        bad = list(robot.neutral)
        bad[0] = True
    with pytest.raises(ValueError, match=words):
        face.render(bad)
    with pytest.raises(ValueError, match=words):
        face.landmarks(bad)


def test_unsafe_but_well_formed_poses_render(face, robot):
    """The simulated face shows what the lab measured, antagonists included."""
    face.render(with_axes(robot, x12=56, x13=255))


def test_numpy_vectors_accepted(face, robot):
    face.render(np.array(robot.neutral, dtype=np.int64))
    face.render(np.array(robot.neutral, dtype=np.float64))


def test_resolution_option(robot, library):
    small = FaceRenderer(robot, width=320, height=240)
    img = small.render(library.get("prototype_surprise_open"), seed=0)
    assert img.shape == (240, 320, 3)
    assert small.landmarks(robot.neutral)[:, 0].max() < 320


TINY = {
    "name": "tiny_face",
    "axes": [
        {"id": 1, "name": "smile_L", "au": "AU12", "side": "L", "neutral": 0, "min": 0, "max": 255},
        {"id": 2, "name": "smile_R", "au": "AU12", "side": "R", "neutral": 0, "min": 0, "max": 255},
        {"id": 3, "name": "brows", "au": "AU1", "side": "C", "neutral": 0, "min": 0, "max": 255},
        {"id": 4, "name": "jaw", "au": "AU26", "side": "C", "neutral": 0, "min": 0, "max": 200},
        {"id": 5, "name": "lids", "au": "AU43", "au_below_neutral": "AU5", "side": "C", "neutral": 100,
         "min": 0, "max": 255},
        {"id": 6, "name": "pucker", "au": "AU18", "side": "C", "neutral": 0, "min": 0, "max": 255},
        {"id": 7, "name": "neck", "au": None, "side": "C", "neutral": 128, "min": 0, "max": 255},
    ],
    "mirrors": [[1, 2]],
    "speed_limits": {"default": 500},
    "arrival_tolerance": {"default": 8},
    "controller": {"feedback": False},      # rendered only: no controller to hear from
}


def test_a_tiny_robot_renders_too(tmp_path):
    path = tmp_path / "tiny_face.yaml"
    path.write_text(yaml.safe_dump(TINY))
    tiny = load_robot(str(path))
    face = FaceRenderer(tiny, face_config={"actuation": {"default_gain": 0.6}}, width=320, height=240)
    neutral = [0, 0, 0, 0, 100, 0, 128]
    assert np.abs(face.render(neutral, seed=0).astype(int) - face.face.image).max() <= 2
    rest = face.landmarks(neutral)
    smile = face.landmarks([255, 0, 0, 0, 100, 0, 128])
    assert smile[LEFT_CORNER, 1] < rest[LEFT_CORNER, 1] - 0.5
    assert abs(smile[RIGHT_CORNER, 1] - rest[RIGHT_CORNER, 1]) < 0.2
    img = face.render([255, 255, 255, 200, 0, 0, 40], seed=1)
    assert img.shape == (240, 320, 3)
    aus = face.action_units([0, 0, 255, 0, 0, 255, 128])
    assert aus["L"]["AU1"] == aus["R"]["AU1"] > 0 and aus["L"]["AU5"] > 0 and aus["L"]["AU18"] > 0
    with pytest.raises(ValueError, match="expected 7 values"):
        face.render([0] * 35)
    with pytest.raises(ValueError, match="x4"):
        face.render([0, 0, 0, 201, 100, 0, 128])      # above the jaw's max


def test_face_file_for_another_robot_is_refused(robot, tmp_path):
    path = tmp_path / "other_face.yaml"
    path.write_text("robot: someone_else\n")
    with pytest.raises(ValueError, match="someone_else"):
        FaceRenderer(robot, face_config=str(path))


def test_missing_default_face_file_says_what_to_do(tmp_path):
    tiny = dict(TINY, name="no_face_file_robot")
    path = tmp_path / "r.yaml"
    path.write_text(yaml.safe_dump(tiny))
    with pytest.raises(FileNotFoundError, match="face_config"):
        FaceRenderer(load_robot(str(path)))
