"""Locking the face box found at neutral (scoring/face_lock.py), on the real
scorer and the simulated face: a pose that hides the face from the detector
is still scored when the box is locked."""
import numpy as np
import pytest

from borfeo_ros.robot.robot_file import load_robot
from borfeo_ros.robot.space import ParameterSpace
from borfeo_ros.scoring import make_backend
from borfeo_ros.scoring.face_lock import FaceBoxLock, FaceLockError, boxes_agree, lock_box
from borfeo_ros.scoring.result import EmotionResult
from borfeo_ros.simface import FaceRenderer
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


class BoxBackend:
    """A backend that takes a fixed face box, for the lock's bookkeeping alone."""
    name, version, face_box = "t", "0", None


def test_a_relock_keeps_an_earlier_box_within_the_detectors_jitter_and_not_beyond():
    earlier = [190, 84, 272, 272]
    jittered = [res((176, 76, 288, 288))] * 3          # the other mode of the simulated camera's lock
    assert boxes_agree(jittered[0].face_box, earlier) and not boxes_agree((150, 84, 272, 272), earlier)
    lock = FaceBoxLock(BoxBackend())
    assert lock.relock(jittered, (), keep=earlier) == (earlier, None)
    assert lock.backend.face_box == earlier
    moved = [res((150, 84, 272, 272))] * 3              # the camera moved by 15% of the face
    assert lock.relock(moved, (), keep=earlier) == ([150, 84, 272, 272], 40.0)
    assert lock.relock(jittered, ()) == ([176, 76, 288, 288], 26.0)    # nothing to keep: what it sees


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


@pytest.mark.slow
def test_a_locked_box_still_reports_a_covered_lens_a_moved_camera_and_noise_as_no_face(scene):
    """Locked, the detector no longer says whether a face is there: the check
    against the neutral frames does, and extreme poses pass it."""
    robot, face, backend = scene
    values, seed = hiding_pose(robot, face, backend)
    frame = face.render(values, seed=seed)
    neutral_frames = [face.render(list(robot.neutral), seed=s) for s in range(3)]
    lock = FaceBoxLock(backend)
    with lock.detecting():
        box, moved = lock.relock([backend.score(f) for f in neutral_frames], neutral_frames)
    assert moved is None and lock.locked
    assert lock.score(frame).face_found                        # the pose the detector loses
    rng = np.random.default_rng(1)
    space = ParameterSpace(robot, "symmetric", "signed")
    for k in range(20):                                       # corners: the most extreme faces
        pose = space.to_values([int(rng.choice([lo, hi])) for lo, hi in space.bounds])
        assert lock.score(face.render(pose, seed=100 + k)).face_found
    neutral = face.render(list(robot.neutral), seed=7)
    covered = (neutral // 32).astype(neutral.dtype)             # sim_nikola's covered lens
    r = lock.score(covered)
    assert not r.face_found and "contrast" in r.message and not r.scores.any()
    moved_camera = np.roll(neutral, box[2] // 3, axis=1)
    r = lock.score(moved_camera)
    assert not r.face_found and "no longer shows the face" in r.message
    assert not lock.score(rng.integers(0, 256, neutral.shape).astype(np.uint8)).face_found
    # A fresh look at neutral after the head moved: locked again, and the shift told.
    shifted = [np.roll(f, 12, axis=1) for f in neutral_frames]
    with lock.detecting():
        box2, moved = lock.relock([backend.score(f) for f in shifted], shifted)
    assert moved >= 6 and box2 != box and lock.score(np.roll(neutral, 12, axis=1)).face_found
    lock.release()
    assert not lock.locked and lock.score(covered).message != r.message
