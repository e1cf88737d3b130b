"""Machine rating of prototype vs optimized expressions, with an injected renderer and scorer."""

import os
from types import SimpleNamespace

import cv2
import numpy as np
import pandas as pd
import pytest
import yaml

from borfeo_ros.analysis.studies import machine_rating as M
from borfeo_ros.emotions import EMOTIONS
from borfeo_ros.robot.expressions import ExpressionLibrary
from borfeo_ros.robot.robot_file import load_robot
from helpers import EXPRESSIONS, NIKOLA
from synthetic_runs import write_synthetic_run

TARGETS = [e for e in EMOTIONS if e != "neutral"]


def render(values):
    """An image that encodes the 35 values (one pixel each)."""
    img = np.zeros((6, 6, 3), np.uint8)
    img.reshape(-1, 3)[:35, 0] = np.asarray(values, np.uint8)
    img[5, 5] = 7
    return img


class Scorer:
    """Deterministic scores from the image; remembers what it returned for which image."""

    def __init__(self):
        self.calls = []

    def __call__(self, bgr):
        v = bgr.astype(float).ravel()
        raw = np.array([1.0 + (v[i::7].sum() % 97) for i in range(7)])
        p = raw / raw.sum()
        self.calls.append((bgr.copy(), p))
        return p

    def lookup(self, bgr):
        for img, p in self.calls:
            if img.shape == bgr.shape and np.array_equal(img, bgr):
                return p
        raise KeyError("image not scored")


@pytest.fixture(scope="module")
def library():
    return ExpressionLibrary(load_robot(NIKOLA), EXPRESSIONS)


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    root = tmp_path_factory.mktemp("runs")
    dirs = {}
    for k, e in enumerate(TARGETS):
        dirs[e] = write_synthetic_run(root, e, n_trials=10, n_initial=4, seed=k, stamp="20261213-0%d0000" % k,
                                      failed=())
    # a second sadness run without best.yaml (its best trial is used), with a torn last line
    dirs["sadness2"] = write_synthetic_run(root, "sadness", n_trials=8, n_initial=3, seed=9,
                                           stamp="20261214-000000", with_best=False, half_written=True)
    return str(root), dirs


def test_table_has_every_emotion_and_both_conditions(runs, library, tmp_path):
    root, dirs = runs
    score = Scorer()
    res = M.machine_rating([root], str(tmp_path / "out"), render=render, score=score, library=library)
    t = res.table
    assert set(t["emotion"]) == set(TARGETS)
    for e in TARGETS:
        assert set(t[t["emotion"] == e]["condition"]) == {"prototype", "borfeo"}
    assert len(t[(t["emotion"] == "sadness") & (t["condition"] == "borfeo")]) == 2
    # values: exactly what the scorer returned for the rendered expression
    for row in t.itertuples():
        if row.condition == "prototype":
            values = library.get("prototype_%s" % row.emotion)
        else:
            run_dir = os.path.join(root, row.variant)
            best_path = os.path.join(run_dir, "best.yaml")
            if os.path.isfile(best_path):
                with open(best_path) as f:
                    values = yaml.safe_load(f)["values"]
            else:
                from borfeo_ros.analysis.reports.report import best_trial, read_run
                values = best_trial(read_run(run_dir))["values"]
        p = score.lookup(render(values))
        assert row.target_score == pytest.approx(p[EMOTIONS.index(row.emotion)])
        assert [getattr(row, "score_%s" % e) for e in EMOTIONS] == pytest.approx(list(p))
    # summary, CSV and Markdown agree with the table
    s = res.summary
    assert list(s.index) == TARGETS and {"prototype", "borfeo"} <= set(s.columns)
    sad = t[(t["emotion"] == "sadness") & (t["condition"] == "borfeo")]["target_score"].mean()
    assert s.loc["sadness", "borfeo"] == pytest.approx(sad) and s.loc["sadness", "n_borfeo"] == 2
    csv = pd.read_csv(res.csv)
    assert len(csv) == len(t) and np.allclose(csv["target_score"], t["target_score"])
    md = open(res.markdown).read()
    for e in TARGETS:
        assert "| %s | %.3f |" % (e, s.loc[e, "prototype"]) in md
    assert "half-written" in md
    assert os.path.getsize(res.figure) > 1000
    assert len(os.listdir(os.path.join(str(tmp_path / "out"), "images"))) == len(t)


def test_open_variants_and_emotion_subset(runs, library):
    root, _ = runs
    score = Scorer()
    res = M.machine_rating([root], None, render=render, score=score, library=library, include_open=True,
                           emotions=["surprise", "fear"])
    t = res.table
    assert set(t["emotion"]) == {"fear", "surprise"}
    assert set(t[t["condition"] == "prototype"]["variant"]) == {"closed", "open"}
    row = t[(t["emotion"] == "surprise") & (t["variant"] == "open")].iloc[0]
    p = score.lookup(render(library.get("prototype_surprise_open")))
    assert row["target_score"] == pytest.approx(p[EMOTIONS.index("surprise")])
    assert "prototype_open" in res.summary.columns and res.csv is None


def test_run_images_are_scored_as_saved(runs, library):
    root, dirs = runs
    score = Scorer()
    res = M.machine_rating([dirs["anger"]], None, render=None, score=score, library=library, image_source="run")
    t = res.table
    with open(os.path.join(dirs["anger"], "best.yaml")) as f:
        best = yaml.safe_load(f)
    b = t[t["condition"] == "borfeo"].iloc[0]
    img = cv2.imread(os.path.join(dirs["anger"], best["image"]))
    assert b["trial_index"] == best["index"]
    assert b["target_score"] == pytest.approx(score.lookup(img)[EMOTIONS.index("anger")])
    proto = t[t["condition"] == "prototype"].iloc[0]
    assert proto["trial_index"] == 0     # the prototype seed trial's saved image
    assert proto["target_score"] == pytest.approx(
        score.lookup(cv2.imread(os.path.join(dirs["anger"], "images", "trial_0000.png")))[EMOTIONS.index("anger")])


def test_scorer_outputs_are_normalized():
    d = {e: i / 10.0 for i, e in enumerate(EMOTIONS)}
    assert M.normalize_scores(d) == (pytest.approx([i / 10.0 for i in range(7)]), True)
    res = SimpleNamespace(scores=np.zeros(7), face_found=False)
    assert M.normalize_scores(res) == ([0.0] * 7, False)
    with pytest.raises(M.MachineRatingError):
        M.normalize_scores([0.5, 0.5])
    with pytest.raises(M.MachineRatingError):
        M.normalize_scores({"anger": 1.0})


def test_no_face_is_nan_and_noted(library):
    res = M.machine_rating([], None, render=render, library=library, emotions=["happiness"],
                           score=lambda bgr: SimpleNamespace(scores=np.zeros(7), face_found=False))
    row = res.table.iloc[0]
    assert row["condition"] == "prototype" and np.isnan(row["target_score"]) and not row["face_found"]
    assert any("no face" in n for n in res.notes)


def test_cli_with_injected_defaults(runs, tmp_path, monkeypatch):
    root, dirs = runs
    score = Scorer()
    seen = {}

    def fake_renderer(robot, seed=0):
        seen["robot"] = robot.name
        return render

    def fake_scorer(backend="minixception"):
        seen["backend"] = backend
        return score, "fake 1"

    monkeypatch.setattr(M, "default_renderer", fake_renderer)
    monkeypatch.setattr(M, "default_scorer", fake_scorer)
    out = str(tmp_path / "cli")
    assert M.main([dirs["fear"], dirs["disgust"], "--out", out, "--open", "--render-seed", "0"]) == 0
    assert seen == {"robot": "nikola", "backend": "minixception"}      # the runs' scorer backend
    t = pd.read_csv(os.path.join(out, "machine_rating.csv"))
    assert set(t["emotion"]) == {"disgust", "fear"} and set(t["condition"]) == {"prototype", "borfeo"}
    assert "fake 1" in open(os.path.join(out, "machine_rating.md")).read()
    assert M.main(["--out", out, "--emotions", "joy"]) == 2


def test_borfeo_is_compared_with_the_better_prototype():
    """Sadness as the issue found it: open 0.65, closed 0.01, borfeo 0.36 is -0.29, not +0.35."""
    rows = [dict(emotion="sadness", condition="prototype", variant="closed", target_score=0.011),
            dict(emotion="sadness", condition="prototype", variant="open", target_score=0.65),
            dict(emotion="sadness", condition="borfeo", variant="run1", target_score=0.36),
            dict(emotion="fear", condition="prototype", variant="closed", target_score=0.20),
            dict(emotion="fear", condition="prototype", variant="open", target_score=0.10),
            dict(emotion="fear", condition="borfeo", variant="run2", target_score=0.50)]
    s = M.summarize(pd.DataFrame(rows))
    assert s.loc["sadness", "best_prototype"] == pytest.approx(0.65)
    assert s.loc["sadness", "borfeo_minus_best_prototype"] == pytest.approx(0.36 - 0.65)
    assert s.loc["fear", "borfeo_minus_best_prototype"] == pytest.approx(0.30)
    md = M.markdown_table(s)
    assert "| sadness | 0.011 | 0.650 | 0.360 | 0.650 | -0.290 | 1 |" in md
    assert "borfeo_minus_prototype" not in s.columns
