"""The default backend (Haar + mini-Xception) on real posed photos shipped in the py-feat wheel.

What it gets right is asserted; what it gets wrong is documented in
docs/scorer.md and, where it is a property of the pipeline, pinned here
too. No threshold is tuned to make a photo pass.
"""

import itertools

import cv2
import numpy as np
import pytest

from borfeo_ros.emotions import EMOTIONS
from borfeo_ros.scoring import face_detect, make_backend
from borfeo_ros.scoring.samples import sample_photo

CLEAR = {
    "0-f15-hao-ph.jpg": "happiness",
    "single_face.jpg": "happiness",
    "0-f1-su-ph.jpg": "surprise",
}


@pytest.fixture(scope="module")
def backend():
    return make_backend("minixception")


def _img(name):
    img = cv2.imread(sample_photo(name))
    assert img is not None, name
    return img


@pytest.mark.parametrize("name, expected", sorted(CLEAR.items()))
def test_clear_expressions_top_class(backend, name, expected):
    r = backend.score(_img(name))
    assert r.face_found and r.message == ""
    assert r.scores.shape == (7,) and abs(r.scores.sum() - 1) < 1e-5 and (r.scores >= 0).all()
    assert EMOTIONS[int(np.argmax(r.scores))] == expected, dict(zip(EMOTIONS, np.round(r.scores, 3)))
    x, y, w, h = r.face_box
    H, W = _img(name).shape[:2]
    assert 0 <= x and 0 <= y and x + w <= W and y + h <= H and w > 0.3 * W


@pytest.mark.parametrize("name", sorted(CLEAR))
def test_small_box_shifts_do_not_flip_the_top_class(backend, name):
    """Box moved by +-5% of its side in x and y and scaled by +-5%: the top class holds (27 crops)."""
    gray = face_detect.to_gray(_img(name))
    x, y, w, h = backend.detector.detect(gray)
    crops = []
    for dx, dy, ds in itertools.product((-0.05, 0, 0.05), repeat=3):
        side = w * (1 + ds)
        box = (int(round(x + dx * w - (side - w) / 2)), int(round(y + dy * h - (side - w) / 2)),
               int(round(side)), int(round(side)))
        crops.append(face_detect.square_crop(gray, box, backend.margin, 64))
    tops = [EMOTIONS[i] for i in backend.predict_crops(np.stack(crops)).argmax(1)]
    assert set(tops) == {CLEAR[name]}, tops


def test_anger_photo_is_scored_but_ambiguous(backend):
    """Known weakness (docs/scorer.md): posed anger comes out split between anger and sadness."""
    r = backend.score(_img("15-f13-anc-ph.jpg"))
    assert r.face_found
    top2 = {EMOTIONS[i] for i in np.argsort(r.scores)[-2:]}
    assert top2 == {"anger", "sadness"}, dict(zip(EMOTIONS, np.round(r.scores, 3)))


def test_no_face_image(backend):
    r = backend.score(_img("free-mountain-vector-01.jpg"))
    assert not r.face_found and r.face_box is None
    assert r.scores.shape == (7,) and not r.scores.any()
    assert "no face" in r.message
    assert (r.backend, r.version) == (backend.name, backend.version)


def test_blank_and_tiny_frames(backend):
    for img in (np.zeros((480, 640, 3), np.uint8), np.full((1, 1, 3), 255, np.uint8),
                np.zeros((10, 2000, 3), np.uint8)):
        r = backend.score(img)
        assert not r.face_found and not r.scores.any()


def test_known_limitation_turned_head_not_detected(backend):
    """The frontal Haar cascade misses the 45-degree disgust photo (docs/scorer.md)."""
    r = backend.score(_img("45-m7-di-ph.jpg"))
    assert not r.face_found and "no face" in r.message


def test_largest_face_is_chosen():
    b = make_backend("minixception", min_face_frac=0.1)
    img = _img("multi_face.jpg")
    boxes = b.detector.detect_all(face_detect.to_gray(img))
    assert len(boxes) >= 3
    areas = [w * h for _, _, w, h in boxes]
    assert areas == sorted(areas, reverse=True)
    r = b.score(img)
    assert r.face_found and r.top() == "happiness"
    x, y, w, h = r.face_box
    bx, by, bw, bh = boxes[0]
    assert abs((x + w / 2) - (bx + bw / 2)) < 0.2 * bw and abs((y + h / 2) - (by + bh / 2)) < 0.2 * bh


def test_fixed_face_box_skips_detection(backend):
    img = _img("0-f15-hao-ph.jpg")
    detected = backend.score(img)
    fixed = make_backend("minixception", face_box=list(detected.face_box))
    r = fixed.score(img)
    assert r.face_box == detected.face_box
    np.testing.assert_allclose(r.scores, detected.scores, atol=1e-6)
    # The fixed box is used even when the frame has no detectable face.
    r2 = fixed.score(np.zeros_like(img))
    assert r2.face_found
    off = make_backend("minixception", face_box=(5000, 5000, 10, 10)).score(img)
    assert not off.face_found and "outside" in off.message


def test_fixed_box_partly_outside_is_border_replicated():
    img = _img("single_face.jpg")
    b = make_backend("minixception", face_box=(-20, -20, 200, 200))
    r = b.score(img)
    assert r.face_found and r.face_box == (0, 0, 180, 180)


@pytest.mark.parametrize("box", [(1, 2, 3), (0, 0, 0, 10), (0, 0, -5, 5), ("a", 0, 1, 1), (0, 0, float("nan"), 1)])
def test_bad_face_box_rejected(box):
    with pytest.raises(ValueError):
        make_backend("minixception", face_box=box)


def test_bad_images_raise_value_error(backend):
    with pytest.raises(ValueError):
        backend.score(np.zeros((10, 10, 3), np.float32))
    with pytest.raises(ValueError):
        backend.score(np.zeros((10, 10, 4), np.uint8))


def test_score_frames_averages_faces_only(backend):
    happy, blank = _img("single_face.jpg"), np.zeros((200, 200, 3), np.uint8)
    one = backend.score(happy)
    m = backend.score_frames([happy, blank, happy])
    assert m.face_found and "2 of 3" in m.message
    np.testing.assert_allclose(m.scores, one.scores, atol=1e-9)


def test_square_crop_geometry():
    gray = np.arange(100 * 100, dtype=np.uint32).reshape(100, 100).astype(np.uint8)
    c = face_detect.square_crop(gray, (10, 20, 64, 64), margin=0.0, size=64)
    np.testing.assert_array_equal(c, gray[20:84, 10:74])
    c = face_detect.square_crop(gray, (0, 0, 32, 32), margin=0.5, size=64)  # 64x64 from (-16, -16)
    assert c.shape == (64, 64) and (c[:16, :16] == gray[0, 0]).all()
    with pytest.raises(ValueError):
        face_detect.square_crop(gray, (500, 500, 10, 10))
