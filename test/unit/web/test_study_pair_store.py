"""The pairwise study's design and on-disk state: pairs.csv from the export, choices as given, resume, refusals."""

import csv
import json
import os
import urllib.error
import urllib.request
from collections import Counter

import pandas as pd
import pytest

from borfeo_ros.analysis.studies import pair_study as PS
from borfeo_ros.analysis.studies import stimuli as X
from borfeo_web.access import resolve_access
from borfeo_web.pair_store import PairStore
from borfeo_web.server import WebServer
from borfeo_web.study import main as study_main
from borfeo_web.study import make_app
from borfeo_web.study_store import Refused, StudyError
from test_stimuli import make_prototypes, make_run


@pytest.fixture
def export(tmp_path):
    runs = [make_run(tmp_path / "runs", e, seed=j) for j, e in enumerate(["sadness", "fear"])]
    out = str(tmp_path / "export")
    X.export_stimuli(runs, out, prototypes=make_prototypes(tmp_path, ["sadness", "fear"]), k=2, n_participants=4,
                     seed=2)
    return out


def test_the_pair_design_is_drawn_within_each_emotion_and_balanced(export):
    pairs = PS.write_pair_design(export)
    manifest = pd.read_csv(os.path.join(export, "manifest.csv"))
    target = dict(zip(manifest["stimulus"], manifest["target"]))
    assert list(pairs.columns) == PS.PAIRS_HEADER
    assert sorted(pairs["participant"].unique()) == ["P01", "P02", "P03", "P04"]    # the export's codes
    assert all(target[a] == target[b] == g for a, b, g in zip(pairs["stimulus_a"], pairs["stimulus_b"],
                                                              pairs["group"]))
    for _, g in pairs.groupby("participant"):
        assert sorted(g["position"]) == list(range(1, len(g) + 1))
        assert len(g) == 2 * 6                                   # 4 stimuli per emotion: all 6 pairs of each
        assert len({frozenset(p) for p in zip(g["stimulus_a"], g["stimulus_b"])}) == len(g)   # no pair twice
        seen = Counter(list(g["stimulus_a"]) + list(g["stimulus_b"]))
        assert set(seen.values()) == {3}                          # each stimulus equally often
    left = Counter(pairs["stimulus_a"])
    right = Counter(pairs["stimulus_b"])
    assert all(abs(left[s] - right[s]) <= 2 for s in target)     # sides alternated
    # Written once: a second call returns the file as it is; the same seed gives the same design.
    again = PS.write_pair_design(export, seed=99)
    pd.testing.assert_frame_equal(again, PS.read_pairs(os.path.join(export, PS.PAIRS_FILE)))
    fresh = PS.write_pair_design(export, overwrite=True)
    pd.testing.assert_frame_equal(fresh.reset_index(drop=True), again.reset_index(drop=True), check_dtype=False)
    fewer = PS.write_pair_design(export, pairs_per_group=3, overwrite=True)
    assert fewer.groupby("participant").size().eq(6).all()


def test_choices_resume_and_refusals(export):
    PS.write_pair_design(export)
    s = PairStore(export)
    with pytest.raises(Refused, match="no participant code"):
        s.start("")
    p = s.start_new()
    assert p["participant"] == "P01" and p["done"] == 0 and p["total"] == 12
    first = p["item"]
    with pytest.raises(Refused, match="choice must be left, right or tie") as e:
        s.answer("P01", first.position, first.stimulus_a, first.stimulus_b, "up")
    assert e.value.status == 400
    second = s.plans["P01"][1]
    with pytest.raises(Refused, match="not the next pair") as e:
        s.answer("P01", second.position, second.stimulus_a, second.stimulus_b, "left")
    assert e.value.status == 409
    for bad in (True, "x", 1.5, None):
        with pytest.raises(Refused, match="position must be an integer"):
            s.answer("P01", bad, first.stimulus_a, first.stimulus_b, "left")
    s.answer("P01", first.position, first.stimulus_a, first.stimulus_b, "left")
    # A duplicate (a double tap) or a stale page (another tab still showing the first pair) is refused.
    with pytest.raises(Refused, match="answered already") as e:
        s.answer("P01", first.position, first.stimulus_a, first.stimulus_b, "right")
    assert e.value.status == 409
    s.answer("P01", second.position, second.stimulus_a, second.stimulus_b, "tie")
    with pytest.raises(Refused, match="has not started"):
        s.answer("P02", 1, "x", "y", "left")

    # A new server on the same folder continues where P01 stopped, and P01's code is taken.
    s2 = PairStore(export)
    assert s2.progress("P01")["done"] == 2 and s2.progress("P01")["item"] == s.plans["P01"][2]
    assert s2.start_new()["participant"] == "P02"
    for item in s2.plans["P01"][2:]:
        s2.answer("P01", item.position, item.stimulus_a, item.stimulus_b, "right")
    assert s2.progress("P01")["finished"] and s2.progress("P01")["item"] is None
    with pytest.raises(Refused, match="has finished"):
        s2.start("p01")
    with pytest.raises(Refused, match="has finished"):
        PairStore(export).answer("P01", first.position, first.stimulus_a, first.stimulus_b, "left")
    with open(s2.comparisons_path, newline="") as f:
        rows = list(csv.DictReader(f))
    assert [r["choice"] for r in rows] == ["a", "tie"] + ["b"] * 10
    assert [(int(r["position"]), r["stimulus_a"], r["stimulus_b"]) for r in rows] == [
        (i.position, i.stimulus_a, i.stimulus_b) for i in s.plans["P01"]]
    # the analysis reads the file as written
    PS.load_comparisons(s2.comparisons_path, manifest=PS.load_manifest(os.path.join(export, "manifest.csv")))


def test_a_damaged_comparisons_file_or_design_is_refused(export, tmp_path):
    with pytest.raises(StudyError, match="pairs.csv: no such file"):
        PairStore(export)
    PS.write_pair_design(export)
    s = PairStore(export)
    s.start("P01")
    item = s.plans["P01"][0]
    s.answer("P01", item.position, item.stimulus_a, item.stimulus_b, "left")
    with open(s.comparisons_path) as f:
        lines = f.readlines()
    with open(s.comparisons_path, "a") as f:
        f.write(lines[1])                                        # the same pair twice
    with pytest.raises(StudyError, match="answered position 1 twice"):
        PairStore(export)


def _post(url, body):
    req = urllib.request.Request(url, data=json.dumps(body).encode(), headers={"Content-Type": "application/json"})
    try:
        with urllib.request.urlopen(req, timeout=5) as r:
            return r.status, json.loads(r.read())
    except urllib.error.HTTPError as e:
        return e.code, json.loads(e.read())


def test_the_json_api_of_a_pairwise_study(export):
    PS.write_pair_design(export)
    server = WebServer(make_app(PairStore(export)), resolve_access("127.0.0.1", 0, None)).start()
    try:
        with urllib.request.urlopen(server.local_url("/api/study"), timeout=5) as r:
            info = json.loads(r.read())
        assert info["mode"] == "pairwise" and info["faces"] == 12 and "side by side" in info["consent"]
        st, p = _post(server.local_url("/api/start"), {"new": True})
        assert st == 200
        n = p["next"]
        assert n["kind"] == "pair" and n["image_a"] == "/stimulus/" + n["stimulus_a"]
        assert n["question"] in ("sad", "afraid")
        body = dict(participant="P01", position=n["position"], stimulus_a=n["stimulus_a"],
                    stimulus_b=n["stimulus_b"], choice="right")
        assert _post(server.local_url("/api/answer"), body)[0] == 200
        st, err = _post(server.local_url("/api/answer"), body)
        assert st == 409 and "answered already" in err["error"]
        st, err = _post(server.local_url("/api/answer"), {"participant": "P01"})
        assert st == 400 and "missing" in err["error"]
    finally:
        server.stop()


def test_rating_study_mode_pairwise_writes_the_design_when_the_export_has_none(export, capsys, monkeypatch):
    # Serving stops at once: the store and the design are what this checks.
    monkeypatch.setattr("borfeo_web.study.WebServer.start", lambda self: (_ for _ in ()).throw(ValueError("stop")))
    assert study_main([export, "--mode", "pairwise", "--pairs-per-emotion", "2"]) == 2
    assert "stop" in capsys.readouterr().err
    assert PS.read_pairs(os.path.join(export, PS.PAIRS_FILE)).groupby("participant").size().eq(4).all()


def test_export_stimuli_mode_pairwise_writes_pairs_csv(tmp_path, capsys):
    runs = [make_run(tmp_path / "runs", e, seed=j) for j, e in enumerate(["sadness", "fear"])]
    out = str(tmp_path / "cli")
    assert X.main([str(tmp_path / "runs"), "-o", out, "-p", make_prototypes(tmp_path, ["sadness", "fear"]),
                   "-k", "1", "--participants", "3", "--crop", "frame", "--score", "none", "--mode", "pairwise"]) == 0
    assert "6 pairs for each of 3 participants" in capsys.readouterr().out    # 3 stimuli per emotion: 3 pairs each
    pairs = PS.read_pairs(os.path.join(out, PS.PAIRS_FILE))
    assert pairs.groupby("participant").size().eq(6).all() and len(runs) == 2
    # --overwrite replaces the design with the export; a Likert export has none
    assert X.main([str(tmp_path / "runs"), "-o", out, "-k", "1", "--crop", "frame", "--overwrite"]) == 0
    assert not os.path.exists(os.path.join(out, PS.PAIRS_FILE))


def test_rating_study_pairwise_has_no_jspsych_export(export, capsys):
    assert study_main([export, "--mode", "pairwise", "--jspsych", export + "_js"]) == 2
    assert "for the Likert study" in capsys.readouterr().err and not os.path.exists(export + "_js")


def test_the_likert_and_the_pairwise_study_of_one_export_keep_their_own_sessions(export):
    from borfeo_web.study import study_id
    from borfeo_web.study_store import StudyStore
    PS.write_pair_design(export)
    likert = StudyStore(export, attention_every=0)
    likert.start("P01")
    for stim in likert.orders["P01"]:
        likert.answer("P01", stim, {e: 3 for e in ("anger", "disgust", "fear", "happiness", "sadness", "surprise",
                                                   "neutral")})
    assert likert.progress("P01")["finished"]
    pair = PairStore(export)                                   # the same responses folder
    assert not pair.progress("P01")["finished"] and pair.start("P01")["done"] == 0
    assert "P01" not in PairStore(export).finished and StudyStore(export, attention_every=0).progress("P01")["finished"]
    assert study_id(pair) != study_id(likert)                   # a browser keeps a code for each
