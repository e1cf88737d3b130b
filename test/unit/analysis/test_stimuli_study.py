"""The export as one study path: render_prototypes' names, computed prototype scores, filters, face crops."""

import os
import sys

import cv2
import numpy as np
import pandas as pd
import pytest
import yaml

from borfeo_ros.analysis import face_crop as C
from borfeo_ros.analysis.studies import stimuli as X
from borfeo_ros.emotions import EMOTIONS
from helpers import NIKOLA
from test_stimuli import make_image, make_run


def render_prototypes_folder(root, emotions):
    """What `render_prototypes --frames DIR` writes: neutral.png, prototype_<e>.png, prototype_<e>_open.png."""
    d = os.path.join(str(root), "frames")
    make_image(os.path.join(d, "neutral.png"), 1)
    for k, e in enumerate(emotions):
        make_image(os.path.join(d, "prototype_%s.png" % e), 100 + k)
        make_image(os.path.join(d, "prototype_%s_open.png" % e), 200 + k)
    return d


class ByteScorer:
    """Scores from an image's bytes (so each image gets its own, known scores)."""

    def __init__(self):
        self.seen = 0

    def __call__(self, bgr):
        self.seen += 1
        raw = np.array([1.0 + (bgr.astype(float).ravel()[i::7].sum() % 89) for i in range(7)])
        return raw / raw.sum()


def test_render_prototypes_names_and_computed_scores(tmp_path):
    emotions = ["sadness", "fear"]
    runs = [make_run(tmp_path / "runs", e, seed=j) for j, e in enumerate(emotions)]
    frames = render_prototypes_folder(tmp_path, emotions)
    found = X.find_prototypes(frames)
    assert sorted(found) == ["fear", "sadness"]                  # neutral.png is not a prototype of a target
    assert sorted(found["sadness"]) == ["closed", "open"]
    assert found["sadness"]["open"]["image"].endswith("prototype_sadness_open.png")
    scorer = ByteScorer()
    res = X.export_stimuli(runs, str(tmp_path / "out"), prototypes=frames, k=2, score=scorer,
                           scorer_label="bytes 1")
    m = res.manifest
    protos = m[m["condition"] == "prototype"]
    assert len(protos) == 4 and scorer.seen == 4
    for r in protos.itertuples():
        expect = ByteScorer()(cv2.imread(r.original_image))
        got = [getattr(r, "score_" + e) for e in EMOTIONS]
        assert np.allclose(got, expect)
        assert r.machine_score == pytest.approx(expect[EMOTIONS.index(r.target)])
    # borfeo stimuli carry their trial's seven scores
    b = m[m["condition"] == "borfeo"].iloc[0]
    run = X.load_run([d for d in runs if os.path.basename(d).startswith(b["target"])][0])
    trial = [t for t in run.trials if t["index"] == b["trial_index"]][0]
    assert [b["score_" + e] for e in EMOTIONS] == pytest.approx([trial["scores"][e] for e in EMOTIONS])
    info = yaml.safe_load(open(os.path.join(res.out_dir, "export.yaml")))
    assert info["prototype_scorer"] == "bytes 1"
    on_disk = pd.read_csv(os.path.join(res.out_dir, "manifest.csv"))
    assert set("score_" + e for e in EMOTIONS) <= set(on_disk.columns)


def test_prototypes_of_emotions_without_runs_are_left_out(tmp_path):
    runs = [make_run(tmp_path / "runs", "fear")]
    frames = render_prototypes_folder(tmp_path, ["fear", "sadness", "anger"])   # as render_prototypes: all
    res = X.export_stimuli(runs, str(tmp_path / "out"), prototypes=frames, k=1)
    assert set(res.manifest["target"]) == {"fear"} and (res.manifest["condition"] == "prototype").sum() == 2
    assert any("prototypes of anger, sadness left out" in n for n in res.notes)
    runs.append(make_run(tmp_path / "runs", "happiness"))
    with pytest.raises(X.StimulusExportError, match="runs only: happiness"):
        X.export_stimuli(runs, str(tmp_path / "out2"), prototypes=frames)


def test_prototype_without_face_has_no_score(tmp_path):
    runs = [make_run(tmp_path / "runs", "fear")]
    frames = render_prototypes_folder(tmp_path, ["fear"])

    def no_face(bgr):
        class R:
            scores = np.zeros(7)
            face_found = False
        return R()
    res = X.export_stimuli(runs, str(tmp_path / "out"), prototypes=frames, k=1, score=no_face)
    p = res.manifest[res.manifest["condition"] == "prototype"]
    assert p["machine_score"].isna().all()
    assert any("found no face" in n for n in res.notes)


def test_min_trials_and_min_score(tmp_path):
    long_run = make_run(tmp_path / "runs", "fear", stamp="20261213-050000", n=12, seed=1)
    short_run = make_run(tmp_path / "runs", "fear", stamp="20261213-060000", n=6, seed=2)
    res = X.export_stimuli([long_run, short_run], str(tmp_path / "a"), k=3, min_trials=10)
    assert set(res.manifest["source_run"]) == {os.path.basename(long_run)}
    assert any("6 trials < min_trials 10" in n for n in res.notes)
    with pytest.raises(X.StimulusExportError, match="at least 20 trials"):
        X.export_stimuli([long_run, short_run], str(tmp_path / "b"), min_trials=20)
    # min_score on the trial's target score
    run = X.load_run(long_run)
    fear = sorted(float(t["scores"]["fear"]) for t in run.trials if t.get("status") == "ok" and t["phase"] != "seed")
    cut = fear[-2]
    res = X.export_stimuli([long_run], str(tmp_path / "c"), k=5, min_distance=0, min_score=cut)
    assert (res.manifest["machine_score"] >= cut).all() and len(res.manifest) == 2
    assert any("below min_score" in n for n in res.notes)
    with pytest.raises(X.StimulusExportError, match="min_score"):
        X.export_stimuli([long_run], str(tmp_path / "d"), min_score="high")


def test_face_crop_injected_landmarks(tmp_path):
    """Crops put the given eye corners at the fixed place, whatever the framing."""
    runs = [make_run(tmp_path / "runs", "fear")]

    def landmarks(bgr):
        lm = np.zeros((478, 2))
        lm[C.RIGHT_EYE_OUTER] = (2, 3)
        lm[C.LEFT_EYE_OUTER] = (6, 3)
        return lm
    res = X.export_stimuli(runs, str(tmp_path / "out"), k=2, crop="face", crop_size=50, landmarks=landmarks)
    for img in res.manifest["image"]:
        assert img.endswith(".png")
        assert cv2.imread(os.path.join(res.out_dir, img)).shape == (50, 50, 3)
    with pytest.raises(X.StimulusExportError, match="crop must be one of"):
        X.export_stimuli(runs, str(tmp_path / "x"), crop="square")

    def none(bgr):
        raise ValueError("mediapipe found no face in the photo")
    with pytest.raises(X.StimulusExportError, match="cannot crop the face.*--crop frame"):
        X.export_stimuli(runs, str(tmp_path / "y"), k=1, crop="face", landmarks=none)


def test_alignment_maps_eyes_to_their_places():
    m = C.alignment((100.0, 200.0), (180.0, 220.0), size=400)
    pts = np.array([[100.0, 200.0, 1.0], [180.0, 220.0, 1.0]]) @ m.T
    half = C.EYE_DISTANCE / 2 * 400
    assert pts[0] == pytest.approx([200 - half, C.EYE_Y * 400])
    assert pts[1] == pytest.approx([200 + half, C.EYE_Y * 400])
    assert np.hypot(*(pts[1] - pts[0])) == pytest.approx(C.EYE_DISTANCE * 400)
    with pytest.raises(C.FaceCropError):
        C.alignment((5, 5), (5.5, 5), size=100)


def test_native_stderr_keeps_what_is_not_noise(capfd):
    with C.native_stderr_without(C.MEDIAPIPE_NOISE):
        os.write(2, b"INFO: Created TensorFlow Lite XNNPACK delegate for CPU.\n"
                    b"W0000 00:00:1797781331.165193   20294 inference_feedback_manager.cc:114] Feedback manager "
                    b"requires a model with a single signature inference.\n"
                    b"E0000 00:00:1797781331.2   20294 calculator_graph.cc:887] a real error\n")
        sys.stderr.write("a Python warning\n")
    err = capfd.readouterr().err.splitlines()
    assert sorted(err) == ["E0000 00:00:1797781331.2   20294 calculator_graph.cc:887] a real error",
                           "a Python warning"]


def test_face_crop_of_the_simulated_face(capfd):
    """The real landmark model on two framings of the simulated face: the eyes land at one place,
    without mediapipe's log lines (export_stimuli printed 27 of them for 12 stimuli)."""
    pytest.importorskip("mediapipe")
    from borfeo_ros.robot.robot_file import load_robot
    from borfeo_ros.simface import FaceRenderer
    robot = load_robot(NIKOLA)
    frame = FaceRenderer(robot).render(list(robot.neutral), seed=0)
    shifted = cv2.warpAffine(frame, np.array([[0.8, 0, 60], [0, 0.8, 30]]), (640, 480),
                             borderMode=cv2.BORDER_REPLICATE)
    eyes = []
    for img in (frame, shifted):
        crop = C.align_face(img, size=300)
        assert crop.shape == (300, 300, 3)
        eyes.append(np.array(C.eye_corners(crop)))
    half = C.EYE_DISTANCE / 2 * 300
    target = np.array([[150 - half, C.EYE_Y * 300], [150 + half, C.EYE_Y * 300]])
    for e in eyes:
        assert np.abs(e - target).max() < 6
    err = capfd.readouterr().err
    assert "inference_feedback_manager" not in err and "TensorFlow Lite" not in err and "absl" not in err, err
