"""Locking the face box found at neutral (scoring/face_lock.py), on the real
scorer and the simulated face: a pose that hides the face from the detector
is still scored when the box is locked."""
import numpy as np
import pytest

from borfeo_ros.robot.robot_file import load_robot
from borfeo_ros.scoring import make_backend
from borfeo_ros.scoring.face_lock import FaceBoxLock, FaceLockError, lock_box
from borfeo_ros.scoring.result import EmotionResult
from borfeo_ros.simface import FaceRenderer
from borfeo_ros.robot.space import ParameterSpace
from helpers import NIKOLA


def res(box):
    return EmotionResult(scores=np.full(7, 1 / 7.0), face_found=box is not None, face_box=box,
                         backend="t", version="0")


def test_lock_box_takes_the_median_and_refuses_unsteady_or_missing_faces():
    boxes = [(100, 80, 200, 200), (104, 82, 198, 198), (98, 79, 202, 204), None]
    assert lock_box([res(b) for b in boxes]) == [100, 80, 200, 200]
    with pytest.raises(FaceLockError, match="found on 1 of 3"):
        lock_box([res(boxes[0]), res(None), res(None)])
    with pytest.raises(FaceLockError, match="disagree"):
        lock_box([res((100, 80, 200, 200)), res((100, 80, 200, 200)), res((300, 80, 200, 200))])
    with pytest.raises(FaceLockError):
        lock_box([])


@pytest.fixture(scope="module")
def scene():
    robot = load_robot(NIKOLA)
    face = FaceRenderer(robot, noise=2.0, lighting_jitter=0.02, head_motion=0.0)
    return robot, face, make_backend("minixception", num_threads=1)


def hiding_pose(robot, face, backend):
    """A pose of the simulated face on which the Haar detector finds no face."""
    rng = np.random.default_rng(0)
    space = ParameterSpace(robot, "symmetric", "signed")
    for k in range(400):
        p = [int(rng.choice([lo_, hi_])) for lo_, hi_ in space.bounds]     # the corners hide faces most
        values = space.to_values(p)
        if not backend.score(face.render(values, seed=k)).face_found:
            return values, k
    pytest.skip("no face-hiding pose in 400 corners")


@pytest.mark.slow
def test_a_locked_box_scores_a_pose_that_hides_the_face_and_release_restores_detection(scene):
    robot, face, backend = scene
    neutral = [backend.score(face.render(list(robot.neutral), seed=s)) for s in range(3)]
    box = lock_box(neutral)
    values, seed = hiding_pose(robot, face, backend)
    frame = face.render(values, seed=seed)
    lock = FaceBoxLock(backend)
    lock.lock(box)
    r = backend.score(frame)
    assert r.face_found and list(r.face_box) == box
    with lock.detecting():
        assert not backend.score(frame).face_found      # the detector, for a look at neutral
    assert backend.score(frame).face_found              # locked again after it
    lock.release()
    assert not backend.score(frame).face_found and backend.face_box is None
    with pytest.raises(ValueError):
        FaceBoxLock(object())
