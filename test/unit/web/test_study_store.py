"""The rating study's on-disk state: answers as given, restart in the middle, no overwriting."""

import csv
import json
import os
import urllib.error
import urllib.request

import pytest

from borfeo_ros.analysis.studies import stimuli as X
from borfeo_ros.emotions import EMOTIONS
from borfeo_web.access import resolve_access
from borfeo_web.server import WebServer
from borfeo_web.study import make_app
from borfeo_web.study_store import Refused, StudyError, StudyStore, plan
from test_stimuli import make_prototypes, make_run


@pytest.fixture
def export(tmp_path):
    runs = [make_run(tmp_path / "runs", e, seed=j) for j, e in enumerate(["sadness", "fear"])]
    out = str(tmp_path / "export")
    X.export_stimuli(runs, out, prototypes=make_prototypes(tmp_path, ["sadness", "fear"]), k=1, n_participants=2)
    return out


def ones(v=3):
    return {e: v for e in EMOTIONS}


def test_answers_restart_and_refusals(export):
    s = StudyStore(export, attention_every=4)
    for no_code in (None, "", "  "):
        with pytest.raises(Refused, match="no participant code") as e:
            s.start(no_code)                                    # never a made-up new participant
        assert e.value.status == 400
    assert not s.started
    p = s.start_new()
    assert p["participant"] == "P01" and p["done"] == 0 and p["item"].stimulus == s.orders["P01"][0]
    with pytest.raises(Refused) as e:
        s.answer("P01", s.orders["P01"][1], ones())             # not the next page
    assert e.value.status == 409 and "not the next page" in e.value.message
    for bad, what in (({"anger": 3}, "seven emotions"), (dict(ones(), anger=8), "1..7"),
                      (dict(ones(), anger=True), "integer"), (dict(ones(), anger="3"), "integer")):
        with pytest.raises(Refused, match=what):
            s.answer("P01", s.orders["P01"][0], bad)
    s.answer("P01", s.orders["P01"][0], ones(5))
    with pytest.raises(Refused, match="answered already"):
        s.answer("P01", s.orders["P01"][0], ones(1))
    with pytest.raises(Refused) as e:
        s.start("P99")
    assert e.value.status == 404

    # A new server on the same folder continues where P01 stopped.
    s2 = StudyStore(export, attention_every=4)
    assert s2.progress("P01")["item"].stimulus == s.orders["P01"][1]
    assert s2.start_new()["participant"] == "P02"               # P01 is taken
    for item in s2.plans["P01"][1:]:
        vals = ones(2)
        if item.kind == "attention":
            vals[item.rated] = item.expected
        s2.answer("P01", item.stimulus, vals, kind=item.kind)
    assert s2.progress("P01")["finished"]
    with pytest.raises(Refused, match="has finished"):
        s2.start("P01")
    with pytest.raises(Refused, match="has finished"):
        StudyStore(export, attention_every=4).answer("P01", s.orders["P01"][0], ones())
    with open(s2.ratings_path, newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == len(EMOTIONS) * len(s.orders["P01"])
    assert [r["rating"] for r in rows[:7]] == ["5"] * 7
    with open(s2.attention_path, newline="") as f:
        assert len(list(csv.DictReader(f))) == len(s.orders["P01"]) // 4


def test_plan_is_stable_and_checks_placed():
    a = plan(["s1", "s2", "s3", "s4", "s5"], "P01", attention_every=2, seed=3)
    assert [i.kind for i in a] == ["stimulus", "stimulus", "attention", "stimulus", "stimulus", "attention",
                                   "stimulus"]
    assert a == plan(["s1", "s2", "s3", "s4", "s5"], "P01", attention_every=2, seed=3)
    assert all(2 <= i.expected <= 6 and i.rated in EMOTIONS for i in a if i.kind == "attention")
    assert [i.kind for i in plan(["s1", "s2"], "P01", attention_every=0)] == ["stimulus", "stimulus"]


def test_bad_export_folders(tmp_path, export):
    with pytest.raises(StudyError, match="no such folder"):
        StudyStore(str(tmp_path / "nope"))
    os.remove(os.path.join(export, "orders.csv"))
    with pytest.raises(StudyError, match="orders.csv"):
        StudyStore(export)


def test_http_api_refuses_with_reasons(export):
    store = StudyStore(export, attention_every=0)
    with WebServer(make_app(store), resolve_access("127.0.0.1", 0)) as server:
        def call(path, body=None):
            req = urllib.request.Request(server.local_url(path), data=None if body is None else
                                         json.dumps(body).encode(), headers={"Content-Type": "application/json"})
            try:
                with urllib.request.urlopen(req, timeout=10) as r:
                    return r.status, json.loads(r.read())
            except urllib.error.HTTPError as e:
                return e.code, json.loads(e.read())
        info = call("/api/study")[1]
        assert info["emotions"] == list(EMOTIONS) and len(info["study_id"]) == 12
        status, err = call("/api/start", {})
        assert status == 400 and "new participant" in err["error"] and not store.started
        assert call("/api/start", {"participant": "P01", "new": True})[0] == 400
        status, p = call("/api/start", {"new": True})
        assert status == 200 and p["participant"] == "P01"
        assert p["next"]["image"] == "/stimulus/" + store.orders["P01"][0]
        assert call("/api/answer", {"participant": "P01"})[0] == 400
        status, err = call("/api/answer", {"participant": "P01", "stimulus": store.orders["P01"][1],
                                           "ratings": ones()})
        assert status == 409 and "next page" in err["error"]
        status, p = call("/api/answer", {"participant": "P01", "stimulus": store.orders["P01"][0],
                                         "ratings": ones()})
        assert status == 200 and p["done"] == 1
        assert call("/stimulus/stim_999")[0] == 404
        with urllib.request.urlopen(server.local_url(p["next"]["image"]), timeout=10) as r:
            assert r.read()[:4] == b"\x89PNG"


def test_participants_answer_at_the_same_time(export):
    """Two participants' answers arrive interleaved: each face's seven rows stay together, in each order."""
    import threading
    store = StudyStore(export, attention_every=3)
    errors = []
    with WebServer(make_app(store), resolve_access("127.0.0.1", 0)) as server:
        def post(path, body):
            req = urllib.request.Request(server.local_url(path), data=json.dumps(body).encode(),
                                         headers={"Content-Type": "application/json"})
            with urllib.request.urlopen(req, timeout=10) as r:
                return json.loads(r.read())

        def participant(code, value):
            try:
                p = post("/api/start", {"participant": code})
                while p["next"] is not None:
                    n = p["next"]
                    vals = ones(value)
                    if n["kind"] == "attention":
                        vals[n["rated"]] = n["expected"]
                    p = post("/api/answer", dict(participant=code, stimulus=n["stimulus"], kind=n["kind"],
                                                 ratings=vals))
            except Exception as e:   # reported below, in the test's thread
                errors.append((code, e))
        threads = [threading.Thread(target=participant, args=(c, v)) for c, v in (("P01", 2), ("P02", 6))]
        for t in threads:
            t.start()
        for t in threads:
            t.join(60)
    assert not errors
    with open(store.ratings_path, newline="") as f:
        rows = list(csv.DictReader(f))
    for k in range(0, len(rows), 7):
        block = rows[k:k + 7]
        assert len({(r["participant"], r["stimulus"]) for r in block}) == 1
        assert [r["rated"] for r in block] == list(EMOTIONS)
    for code, v in (("P01", "2"), ("P02", "6")):
        mine = [r for r in rows if r["participant"] == code]
        assert [r["stimulus"] for r in mine[::7]] == store.orders[code]
        assert {r["rating"] for r in mine} == {v}
    assert store.finished == {"P01", "P02"}
