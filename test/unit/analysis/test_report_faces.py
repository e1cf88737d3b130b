"""The report gallery's faces: crops framed as export_stimuli frames them, each opening its full frame."""

import base64
import os

import cv2
import numpy as np
import pytest
import yaml

from borfeo_ros.analysis.face_crop import align_face
from borfeo_ros.analysis.reports import report as R
from borfeo_ros.analysis.reports.report_faces import (
    ALIGNED,
    BOX_MARGIN,
    CROP_SIZE,
    DETECTED_BOX,
    LOCKED_BOX,
    WHOLE_FRAME,
    FaceCropper,
)
from borfeo_ros.scoring.face_detect import square_crop
from synthetic_runs import write_synthetic_run
from test_report import check_refs, parse


def frame(h=480, w=640):
    rng = np.random.default_rng(1)
    return cv2.GaussianBlur(rng.integers(0, 256, (h, w, 3), dtype=np.uint8), (0, 0), 2)


def no_face(bgr):
    raise ValueError("no face in the image")


class Detector:
    def __init__(self, box):
        self.box, self.calls = box, 0

    def detect(self, gray):
        assert gray.ndim == 2
        self.calls += 1
        return self.box


def decoded(uri):
    return cv2.imdecode(np.frombuffer(base64.b64decode(uri.split(",", 1)[1]), np.uint8), cv2.IMREAD_COLOR)


def test_the_eyes_go_where_export_stimuli_puts_them():
    img = frame()
    marks = np.zeros((478, 2))
    marks[33], marks[263] = (250, 200), (370, 210)           # a face tilted a little
    crop, how = FaceCropper({}, landmarks=lambda b: marks).crop(img)
    assert how == ALIGNED and crop.shape == (CROP_SIZE, CROP_SIZE, 3)
    assert np.array_equal(crop, align_face(img, size=CROP_SIZE, landmarks=lambda b: marks))


def test_without_landmarks_the_runs_locked_box_frames_every_image():
    img = frame()
    detector = Detector((0, 0, 10, 10))
    cropper = FaceCropper({"face_box_locked": [220, 140, 200, 200]}, landmarks=no_face, detector=detector)
    crop, how = cropper.crop(img)
    assert how == LOCKED_BOX and detector.calls == 0
    assert np.array_equal(crop, square_crop(img, (220, 140, 200, 200), margin=BOX_MARGIN, size=CROP_SIZE))


def test_then_the_detectors_box_then_the_whole_frame():
    img = frame()
    box = (100, 50, 120, 130)
    crop, how = FaceCropper({"face_box_locked": None}, landmarks=no_face, detector=Detector(box)).crop(img)
    assert how == DETECTED_BOX
    assert np.array_equal(crop, square_crop(img, box, margin=BOX_MARGIN, size=CROP_SIZE))
    crop, how = FaceCropper({}, landmarks=no_face, detector=Detector(None)).crop(img)
    assert how == WHOLE_FRAME and crop.shape == (round(480 * CROP_SIZE / 640), CROP_SIZE, 3)
    # a locked box that lies outside this image (another camera size) falls through to the detector
    elsewhere = {"face_box_locked": [900, 900, 50, 50]}
    crop, how = FaceCropper(elsewhere, landmarks=no_face, detector=Detector(box)).crop(img)
    assert how == DETECTED_BOX


def test_a_missing_landmark_model_is_asked_once():
    calls = []

    def missing(bgr):
        calls.append(1)
        raise RuntimeError("mediapipe is not installed")

    cropper = FaceCropper({"face_box_locked": [220, 140, 200, 200]}, landmarks=missing)
    assert [cropper.crop(frame())[1] for _ in range(3)] == [LOCKED_BOX] * 3
    assert len(calls) == 1 and "mediapipe" in cropper.mesh_problem


@pytest.fixture(scope="module")
def face_run(tmp_path_factory):
    root = tmp_path_factory.mktemp("runs")
    return write_synthetic_run(root, "happiness", n_trials=12, n_initial=4, confirm=3, faces=True, seed=0,
                               stamp="20261214-090000")


def test_the_gallery_shows_face_crops_that_open_their_full_frames(face_run, tmp_path):
    res = R.write_report([face_run], str(tmp_path / "out"), with_model=False)
    page = res.run_pages[os.path.normpath(face_run)]
    p, text = check_refs(page)                    # every #frame-N link has its lightbox
    faces = [i for i in p.imgs if i.get("class") == "face"]
    frames = {i["alt"]: i for i in p.imgs if i.get("class") == "frame"}
    with open(os.path.join(face_run, "best.yaml")) as f:
        best = yaml.safe_load(f)
    indices = [0] + [t["index"] for t in best["top_k"]]
    assert [i["alt"] for i in faces] == ["prototype (trial 0)"] + [
        "#%d trial %d" % (k, i) for k, i in enumerate(indices[1:], 1)]
    for index, face in zip(indices, faces):
        original = cv2.imread(os.path.join(face_run, "images", "trial_%04d.png" % index))
        crop = decoded(face["src"])
        assert crop.shape == (CROP_SIZE, CROP_SIZE, 3)
        aligned = align_face(original, size=CROP_SIZE)                           # the simulated face is found
        assert np.abs(crop.astype(int) - aligned).mean() < 3.0                     # (JPEG: not bit for bit)
        assert '<a href="#frame-%d" title="open the full frame"><img class="face" alt="%s"' % (index, face["alt"]) \
            in text
        full = decoded(frames["%s, full frame" % face["alt"]]["src"])
        assert full.shape == original.shape and np.abs(full.astype(int) - original).mean() < 3.0
        assert '<div class="lightbox" id="frame-%d">' % index in text
    assert "cropped by" not in text
    assert os.path.getsize(page) < 1_500_000             # six faces and their full frames, still mailable


def test_an_image_without_a_face_is_shown_whole_and_says_so(tmp_path):
    d = write_synthetic_run(tmp_path, "sadness", n_trials=6, n_initial=3, failed=())    # cartoon images, no face
    res = R.write_report([d], str(tmp_path / "out"), with_model=False, landmarks=no_face)
    p, text = parse(res.run_pages[os.path.normpath(d)])
    faces = [i for i in p.imgs if i.get("class") == "face"]
    assert faces and all(decoded(i["src"]).shape[1] == CROP_SIZE for i in faces)
    assert text.count("cropped by %s" % WHOLE_FRAME) == len(faces)
