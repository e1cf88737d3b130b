"""Stimulus-set export from synthetic optimizer runs."""

import hashlib
import itertools
import json
import os
import re
import subprocess
import sys

import cv2
import numpy as np
import pandas as pd
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from borfeo_ros.analysis.studies import ratings as R
from borfeo_ros.analysis.studies import stimuli as X
from borfeo_ros.emotions import EMOTIONS

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(os.path.dirname(HERE)))
N_ACT = 35


def make_image(path, seed):
    """A tiny PNG unique to ``seed``."""
    rng = np.random.default_rng(seed)
    os.makedirs(os.path.dirname(path), exist_ok=True)
    assert cv2.imwrite(path, rng.integers(0, 256, size=(8, 8, 3), dtype=np.uint8))


def make_run(root, emotion, stamp="20261213-040000", n=12, seed=0, robot_sha="abc123", half_written=False,
             extra=()):
    """A run folder like the optimizer writes: clusters of near-identical good trials, failures, a seed trial."""
    rng = np.random.default_rng(seed)
    d = os.path.join(str(root), "%s_%s" % (emotion, stamp))
    os.makedirs(os.path.join(d, "images"))
    meta = dict(emotion=emotion, robot=dict(name="nikola", file="config/nikola.yaml", sha256=robot_sha),
                space="symmetric", scorer=dict(backend="minixception", version="1"), seed=seed, n_trials=n,
                n_initial=4, objective="target")
    with open(os.path.join(d, "run.yaml"), "w") as f:
        yaml.safe_dump(meta, f)
    centers = rng.integers(0, 256, size=(4, N_ACT))
    lines = []
    for i in range(n):
        phase = "seed" if i == 0 else ("initial" if i < 4 else "model")
        values = np.clip(centers[i % 4] + rng.integers(-3, 4, size=N_ACT), 0, 255).astype(int).tolist()
        failed = i == 5
        scores = {e: float(x) for e, x in zip(EMOTIONS, rng.dirichlet(np.ones(7)))}
        objective = None if failed else round(0.2 + 0.05 * i + (1.0 if i == 0 else 0.0), 4)
        img = None if failed else "images/trial_%04d.png" % i
        if img:
            make_image(os.path.join(d, img), hash((emotion, seed, i)) % (2 ** 32))
        lines.append(json.dumps(dict(
            index=i, phase=phase, params=values, values=values, scores=scores, objective=objective,
            face_found=not failed, status="failed" if failed else "ok", failure="no face" if failed else None,
            image=img, timings=dict(move=0.8, settle=0.5, score=0.02, ask=0.1, tell=0.2, log=0.001),
            stamp="2026-12-13T04:00:%02dZ" % i)))
    lines.extend(extra)
    text = "\n".join(lines) + "\n"
    if half_written:
        text += '{"index": %d, "phase": "model", "values": [1, 2' % n
    with open(os.path.join(d, "trials.jsonl"), "w") as f:
        f.write(text)
    return d


def make_prototypes(root, emotions, variants=("closed", "open")):
    d = os.path.join(str(root), "prototypes")
    for k, (e, v) in enumerate(itertools.product(emotions, variants)):
        make_image(os.path.join(d, "%s_%s.png" % (e, v)), 10_000 + k)
    return d


@pytest.fixture
def study(tmp_path):
    runs = os.path.join(str(tmp_path), "runs")
    emotions = ["happiness", "sadness", "fear"]
    dirs = [make_run(runs, e, seed=j, half_written=(e == "sadness")) for j, e in enumerate(emotions)]
    protos = make_prototypes(tmp_path, emotions)
    return dict(runs=runs, dirs=dirs, protos=protos, emotions=emotions, tmp=tmp_path)


# --- select_dissimilar -------------------------------------------------------------

def test_select_dissimilar_simple():
    trials = [dict(index=0, objective=0.9, values=[0, 0]), dict(index=1, objective=0.8, values=[10, 0]),
              dict(index=2, objective=0.7, values=[100, 0]), dict(index=3, objective=None, values=[200, 0]),
              dict(index=4, objective=0.95, values=[5, 5], status="failed"),
              dict(index=5, objective=0.6, values=[0, 100]), dict(index=6, objective=0.99, values=[1, 1],
                                                                  face_found=False)]
    assert [t["index"] for t in X.select_dissimilar(trials, 3, 60)] == [0, 2, 5]
    assert [t["index"] for t in X.select_dissimilar(trials, 2, 60)] == [0, 2]
    assert [t["index"] for t in X.select_dissimilar(trials, 5, 0)] == [0, 1, 2, 5]
    assert [t["index"] for t in X.select_dissimilar(trials, 3, 10)] == [0, 1, 2]  # exactly 10 apart is enough
    assert X.select_dissimilar(trials, 0, 60) == []
    with pytest.raises(ValueError):
        X.select_dissimilar(trials, -1, 60)
    with pytest.raises(ValueError):
        X.select_dissimilar([dict(objective=1, values=[1, 2]), dict(objective=0.5, values=[1, 2, 3])], 2, 0)


vec = st.lists(st.integers(0, 255), min_size=3, max_size=3)
trial = st.fixed_dictionaries(dict(objective=st.one_of(st.none(), st.floats(-1, 1)), values=vec))


@settings(max_examples=60, deadline=None)
@given(st.lists(trial, max_size=25), st.integers(0, 6), st.floats(0, 300))
def test_select_dissimilar_properties(trials, k, dmin):
    chosen = X.select_dissimilar(trials, k, dmin)
    assert len(chosen) <= k
    objs = [t["objective"] for t in chosen]
    assert objs == sorted(objs, reverse=True)
    for a, b in itertools.combinations(chosen, 2):
        assert np.linalg.norm(np.subtract(a["values"], b["values"])) >= dmin
    if len(chosen) < k:  # greedy is maximal: every usable trial left out is too close to a better chosen one
        for t in trials:
            if t["objective"] is None or any(t is c for c in chosen):
                continue
            assert any(np.linalg.norm(np.subtract(t["values"], c["values"])) < dmin and
                       c["objective"] >= t["objective"] for c in chosen)


# --- reading runs ------------------------------------------------------------------

def test_half_written_last_line_skipped_and_reported(study):
    run = X.load_run(study["dirs"][1])
    assert len(run.trials) == 12
    assert len(run.notes) == 1 and "line 13" in run.notes[0] and "half-written" in run.notes[0]


def test_broken_middle_line_is_an_error(tmp_path):
    d = make_run(tmp_path, "anger", extra=["{not json", '{"index": 99, "phase": "model"}'])
    with pytest.raises(X.StimulusExportError, match=r"trials.jsonl: line 13: invalid JSON"):
        X.load_run(d)


def test_bad_values_key(tmp_path):
    d = make_run(tmp_path, "anger", extra=['{"index": 99, "phase": "model", "objective": 0.5, "values": "x"}'])
    with pytest.raises(X.StimulusExportError, match=r"line 13: key 'values'"):
        X.load_run(d)


# --- export --------------------------------------------------------------------------

def test_export(study):
    out = os.path.join(str(study["tmp"]), "export")
    res = X.export_stimuli([study["runs"]], out, prototypes=study["protos"], k=3, min_distance=60,
                           n_participants=5, seed=42)
    m = pd.read_csv(os.path.join(out, "manifest.csv"))
    # 3 emotions x (3 borfeo + 2 prototypes)
    assert len(m) == 15
    assert (m.groupby(["target", "condition"]).size() == [3, 2] * 3).all()
    # neutral names, only stimulus files in the folder handed to raters
    files = sorted(os.listdir(os.path.join(out, "stimuli")))
    assert files == ["stim_%03d.png" % i for i in range(1, 16)]
    assert m["image"].tolist() == ["stimuli/" + f for f in files]
    # the key: each copied image is the original one
    for r in m.itertuples():
        with open(os.path.join(out, r.image), "rb") as f:
            data = f.read()
        with open(r.original_image, "rb") as f:
            assert f.read() == data
        assert hashlib.sha256(data).hexdigest() == r.image_sha256
    b = m[m.condition == "borfeo"]
    for r in b.itertuples():
        run = [d for d in study["dirs"] if os.path.basename(d) == r.source_run][0]
        t = [t for t in X.load_run(run).trials if t["index"] == r.trial_index][0]
        assert r.original_image == os.path.abspath(os.path.join(run, t["image"]))
        assert r.machine_score == pytest.approx(t["scores"][r.target])
        assert r.objective == pytest.approx(t["objective"])
        assert t["status"] == "ok" and t["phase"] != "seed"
    # dissimilarity within each emotion, and the best trial of each cluster was taken
    for emo, g in b.groupby("target"):
        run = [d for d in study["dirs"] if os.path.basename(d).startswith(emo + "_")][0]
        trials = {t["index"]: t for t in X.load_run(run).trials}
        vecs = [np.array(trials[i]["values"]) for i in g.trial_index]
        for u, v in itertools.combinations(vecs, 2):
            assert np.linalg.norm(u - v) >= 60
        assert sorted(g.trial_index) == [9, 10, 11]  # 0 is the seed trial
    p = m[m.condition == "prototype"]
    assert set(p.variant) == {"closed", "open"} and p.trial_index.isna().all() and p.machine_score.isna().all()
    # condition is not given away by the name order
    assert m.sort_values("stimulus").condition.tolist() != sorted(m.condition.tolist())
    # orders: each participant sees a permutation of all stimuli
    o = pd.read_csv(os.path.join(out, "orders.csv"))
    assert sorted(o.participant.unique()) == ["P01", "P02", "P03", "P04", "P05"]
    for _pid, g in o.groupby("participant"):
        assert g.position.tolist() == list(range(1, 16))
        assert sorted(g.stimulus) == sorted(m.stimulus)
    assert len({tuple(g.stimulus) for _, g in o.groupby("participant")}) == 5
    # questionnaire: one 1..7 item per stimulus x rated emotion
    q = pd.read_csv(os.path.join(out, "questionnaire.csv"))
    assert len(q) == 15 * 7 and (q.scale_min == 1).all() and (q.scale_max == 7).all()
    assert q[q.stimulus == "stim_001"].rated.tolist() == list(EMOTIONS)
    assert q.question.str.startswith("How ").all() and q.min_label.str.startswith("1 = ").all()
    assert not q.astype(str).apply(lambda c: c.str.contains("borfeo|prototype")).any().any()
    info = yaml.safe_load(open(os.path.join(out, "export.yaml")))
    assert info["seed"] == 42 and info["n_stimuli"] == 15
    assert any("half-written" in n for n in info["notes"]) and res.notes == info["notes"]
    # the manifest reads back for the analysis
    assert len(R.load_manifest(os.path.join(out, "manifest.csv"))) == 15


def test_export_reproducible_per_seed(study):
    t = str(study["tmp"])
    kw = dict(prototypes=study["protos"], n_participants=4)
    a = X.export_stimuli(study["runs"], os.path.join(t, "a"), seed=1, **kw)
    b = X.export_stimuli(study["runs"], os.path.join(t, "b"), seed=1, **kw)
    c = X.export_stimuli(study["runs"], os.path.join(t, "c"), seed=2, **kw)
    cols = ["stimulus", "condition", "target", "variant", "trial_index", "image_sha256"]
    pd.testing.assert_frame_equal(a.manifest[cols], b.manifest[cols])
    pd.testing.assert_frame_equal(a.orders, b.orders)
    for f in ("orders.csv", "questionnaire.csv"):
        assert open(os.path.join(t, "a", f)).read() == open(os.path.join(t, "b", f)).read()
    assert a.manifest.image_sha256.tolist() != c.manifest.image_sha256.tolist()
    assert a.orders.stimulus.tolist() != c.orders.stimulus.tolist()
    # a participant's order does not depend on how many participants there are
    more = X.presentation_orders(a.manifest.stimulus.tolist(), 9, 1)
    pd.testing.assert_frame_equal(more[more.participant == "P01"].reset_index(drop=True),
                                  a.orders[a.orders.participant == "P01"].reset_index(drop=True))


def test_export_options_and_errors(study, tmp_path):
    t = str(tmp_path)
    # prototypes as a mapping, with machine scores; seed trials allowed; a subset of emotions
    protos = {"happiness": {"closed": os.path.join(study["protos"], "happiness_closed.png"),
                            "open": {"image": os.path.join(study["protos"], "happiness_open.png"),
                                     "machine_score": 0.7}}}
    res = X.export_stimuli(study["runs"], os.path.join(t, "x"), prototypes=protos, emotions=["happiness"],
                           phases=("seed", "initial", "model"), k=2, n_participants=2)
    m = res.manifest
    assert set(m.target) == {"happiness"} and len(m) == 4
    assert 0 in m.trial_index.dropna().tolist()  # the seed trial (best objective) now eligible
    assert m.set_index("variant").loc["open", "machine_score"] == 0.7
    # emotions of runs and prototypes must match
    with pytest.raises(X.StimulusExportError, match="runs only: fear, sadness"):
        X.export_stimuli(study["runs"], os.path.join(t, "y"), prototypes=protos)
    # an output folder that is not empty
    with pytest.raises(X.StimulusExportError, match="not empty"):
        X.export_stimuli(study["runs"], os.path.join(t, "x"), prototypes=protos, emotions=["happiness"])
    X.export_stimuli(study["runs"], os.path.join(t, "x"), prototypes=protos, emotions=["happiness"], overwrite=True)
    os.makedirs(os.path.join(t, "other"))
    open(os.path.join(t, "other", "keep.txt"), "w").close()
    with pytest.raises(X.StimulusExportError, match="not an earlier export"):
        X.export_stimuli(study["runs"], os.path.join(t, "other"), overwrite=True)
    # more stimuli asked than far-apart trials exist: fewer, reported
    res = X.export_stimuli(study["runs"], os.path.join(t, "z"), prototypes=study["protos"], k=6)
    # (4 clusters of near-identical trials; the seed trial is not eligible)
    assert (res.manifest[res.manifest.condition == "borfeo"].groupby("target").size() == 4).all()
    assert any("only 4 of 6" in n for n in res.notes)
    # runs of another robot
    make_run(os.path.join(t, "runs2"), "anger", robot_sha="other")
    make_run(os.path.join(t, "runs2"), "fear", robot_sha="abc123")
    with pytest.raises(X.StimulusExportError, match="different robots"):
        X.export_stimuli(os.path.join(t, "runs2"), os.path.join(t, "w"))
    res = X.export_stimuli(os.path.join(t, "runs2"), os.path.join(t, "w"), allow_mixed_robots=True)
    assert any("no prototypes" in n for n in res.notes)


def test_missing_image_not_eligible(tmp_path):
    d = make_run(tmp_path / "runs", "anger")
    os.remove(os.path.join(d, "images", "trial_0011.png"))
    res = X.export_stimuli(d, str(tmp_path / "out"), k=3)
    assert 11 not in res.manifest.trial_index.tolist()
    assert any("trial 11: image images/trial_0011.png missing" in n for n in res.notes)


@pytest.mark.slow
def test_export_then_analyse_round_trip(study):
    """Export, let synthetic raters fill the questionnaire (survey columns only), analyse with the manifest."""
    t = str(study["tmp"])
    out = os.path.join(t, "export")
    X.export_stimuli(study["runs"], out, prototypes=study["protos"], n_participants=6, seed=3)
    m = pd.read_csv(os.path.join(out, "manifest.csv"))
    o = pd.read_csv(os.path.join(out, "orders.csv"))
    rng = np.random.default_rng(0)
    cond = m.set_index("stimulus")
    rows = []
    for r in o.itertuples():
        s = cond.loc[r.stimulus]
        for e in EMOTIONS:
            mu = (4.5 if s.condition == "borfeo" else 3.5) if e == s.target else 2
            rows.append((r.participant, r.stimulus, e, int(np.clip(round(rng.normal(mu, 1)), 1, 7))))
    p = os.path.join(t, "survey.csv")
    pd.DataFrame(rows, columns=["participant", "stimulus", "rated", "rating"]).to_csv(p, index=False)
    a = R.run_analysis(p, os.path.join(t, "analysis"), manifest_path=os.path.join(out, "manifest.csv"),
                       plots=False)
    assert len(a.participants) == 6 and a.emotions == ["fear", "happiness", "sadness"]
    assert a.anova["target"].row("condition")["ddof2"] == 5
    c = a.correlation["target"].set_index("emotion")
    assert (c.loc[["fear", "happiness", "sadness"], "n"] == 3).all()  # prototypes have no machine score


def test_cli_and_script(study, tmp_path, capsys):
    out = str(tmp_path / "cli")
    # the test images are noise: whole frames, and the prototypes' scores not computed
    assert X.main([study["runs"], "-o", out, "-p", study["protos"], "--participants", "3", "--seed", "5",
                   "--crop", "frame", "--score", "none"]) == 0
    cap = capsys.readouterr()
    assert "15 stimuli" in cap.out and "half-written" in cap.err
    assert X.main([study["runs"], "-o", out]) == 2
    assert "not empty" in capsys.readouterr().err
    script = os.path.join(REPO, "scripts", "export_stimuli")
    assert os.access(script, os.X_OK)
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    r = subprocess.run([sys.executable, script, study["dirs"][0], "-o", str(tmp_path / "s"), "-k", "2",
                        "--crop", "frame"],
                       cwd=str(tmp_path), env=env, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert re.search(r"^2 stimuli", r.stdout, re.M)
