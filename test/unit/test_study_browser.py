"""The rating-study questionnaire in real headless Chromium: two participants, one stops and resumes.

The ratings file must hold exactly what was clicked, in the participants'
orders, and analyze_ratings must run on it.
"""

import csv
import os

import numpy as np
import pytest

from borfeo_ros.analysis import ratings as R
from borfeo_ros.analysis import stimuli as X
from borfeo_ros.emotions import EMOTIONS
from borfeo_web.access import resolve_access
from borfeo_web.server import WebServer
from borfeo_web.study import make_app
from borfeo_web.study_store import StudyStore

from test_stimuli import make_prototypes, make_run
from web_browser import new_browser, wait_for

TOKEN = "study-token-1234"


@pytest.fixture
def study(tmp_path):
    runs = [make_run(tmp_path / "runs", e, seed=j) for j, e in enumerate(["sadness", "fear"])]
    protos = make_prototypes(tmp_path, ["sadness", "fear"])
    export = str(tmp_path / "export")
    X.export_stimuli(runs, export, prototypes=protos, k=1, n_participants=3, seed=1)
    store = StudyStore(export, attention_every=2)
    server = WebServer(make_app(store), resolve_access("127.0.0.1", 0, TOKEN)).start()
    yield dict(store=store, server=server, export=export, url=server.local_url("/") + "?token=" + TOKEN)
    server.stop()


def by_id(driver, i):
    from selenium.webdriver.common.by import By
    return driver.find_element(By.ID, i)


def visible(driver, i):
    return by_id(driver, i).is_displayed()


def open_and_start(driver, url, code=""):
    driver.get(url)
    wait_for(driver, lambda d: visible(d, "consent-page"), message="consent page")
    assert not by_id(driver, "start").is_enabled()          # consent first
    by_id(driver, "consent-agree").click()
    if code:
        by_id(driver, "code").send_keys(code)
    by_id(driver, "start").click()
    wait_for(driver, lambda d: visible(d, "instructions-page") or visible(d, "error"), message="instructions")


class Rater:
    """Clicks seeded random ratings and remembers them; answers attention checks (right or wrong).

    ``plans``: the store's plans (participant -> pages), to check that each page shown is the
    participant's next one."""

    def __init__(self, seed, plans):
        self.rng = np.random.default_rng(seed)
        self.plans = plans
        self.clicked = []       # (participant, stimulus, emotion, value) of the faces
        self.checks = []        # (participant, check stimulus, rated, expected, value)
        self.shown = {}         # participant -> [(stimulus, kind), ...] in the order shown

    def page(self, driver, participant, wrong_check=False):
        img = by_id(driver, "face-img")
        stim, kind = img.get_attribute("data-stimulus"), img.get_attribute("data-kind")
        values = {e: int(self.rng.integers(1, 8)) for e in EMOTIONS}
        if kind == "attention":
            note = by_id(driver, "attention-note").text
            item = [it for it in self.plans[participant] if it.kind == "attention" and it.stimulus == stim][0]
            assert "choose %d" % item.expected in note
            values[item.rated] = item.expected if not wrong_check else item.expected % 7 + 1
            self.checks.append((participant, stim, item.rated, item.expected, values[item.rated]))
        else:
            self.clicked.extend((participant, stim, e, values[e]) for e in EMOTIONS)
        for e in EMOTIONS:
            assert not by_id(driver, "next").is_enabled()      # all seven scales first
            by_id(driver, "r-%s-%d" % (e, values[e])).click()
        by_id(driver, "next").click()
        self.shown.setdefault(participant, []).append((stim, kind))

    def answer(self, driver, participant, n_pages, wrong_check=False):
        """Answer ``n_pages`` pages, each checked to be the participant's next page of their plan."""
        for _ in range(n_pages):
            expected = self.plans[participant][len(self.shown.get(participant, []))]
            wait_for(driver, lambda d: visible(d, "face-page") and
                     by_id(d, "face-img").get_attribute("data-stimulus") == expected.stimulus and
                     by_id(d, "face-img").get_attribute("data-kind") == expected.kind and
                     not by_id(d, "next").is_enabled(),
                     message="page %s %s" % (expected.kind, expected.stimulus))
            self.page(driver, participant, wrong_check)


@pytest.mark.slow
def test_two_participants_one_stops_and_resumes(study, tmp_path):
    store = study["store"]
    n_pages = len(store.plans["P01"])
    assert n_pages == 6 + 3                                     # 6 faces, a check after every 2nd
    rater = Rater(seed=7, plans=store.plans)

    a = new_browser()
    try:
        open_and_start(a, study["url"])
        assert by_id(a, "my-code").text == "P01"                 # the first unused code
        by_id(a, "begin").click()
        rater.answer(a, "P01", 4, wrong_check=True)             # 3 faces and the first check (answered wrong)
        wait_for(a, lambda d: visible(d, "face-page"))
        by_id(a, "stop").click()
        wait_for(a, lambda d: visible(d, "stopped-page"))
        assert by_id(a, "stopped-code").text == "P01"
        a.save_screenshot(str(tmp_path / "stopped.png"))
    finally:
        a.quit()
    # Everything answered so far is on disk already.
    with open(store.ratings_path) as f:
        assert sum(1 for _ in f) == 1 + 3 * len(EMOTIONS)

    b = new_browser()
    try:
        open_and_start(b, study["url"])
        assert by_id(b, "my-code").text == "P02"
        by_id(b, "begin").click()
        rater.answer(b, "P02", n_pages)
        wait_for(b, lambda d: visible(d, "done-page"), message="P02 done")
    finally:
        b.quit()

    c = new_browser()
    try:
        open_and_start(c, study["url"], code="p01")              # codes are not case-sensitive
        assert visible(c, "resume-note")
        by_id(c, "begin").click()
        rater.answer(c, "P01", n_pages - 4)
        wait_for(c, lambda d: visible(d, "done-page"), message="P01 done")
        # A finished participant cannot start again (nor overwrite their answers).
        open_and_start(c, study["url"], code="P01")
        wait_for(c, lambda d: visible(d, "error"))
        assert "has finished" in by_id(c, "error").text and visible(c, "consent-page")
    finally:
        c.quit()

    # The ratings file is exactly what was clicked, in the order it was clicked.
    with open(store.ratings_path, newline="") as f:
        rows = list(csv.DictReader(f))
    assert [(r["participant"], r["stimulus"], r["rated"], int(r["rating"])) for r in rows] == rater.clicked
    key = {r.stimulus: r for r in store.manifest.itertuples()}
    assert all(r["condition"] == key[r["stimulus"]].condition and r["target"] == key[r["stimulus"]].target
               for r in rows)
    # each participant saw their own order
    for p in ("P01", "P02"):
        faces = [s for s, kind in rater.shown[p] if kind == "stimulus"]
        assert faces == store.orders[p]
    with open(store.attention_path, newline="") as f:
        checks = [(r["participant"], r["stimulus"], r["rated"], int(r["expected"]), int(r["rating"]))
                  for r in csv.DictReader(f)]
    assert checks == rater.checks and len(checks) == 6

    # analyze_ratings runs on it and finds P01's wrong attention check
    out = str(tmp_path / "analysis")
    assert R.main([store.ratings_path, "-m", os.path.join(study["export"], "manifest.csv"), "-o", out,
                   "--no-plots", "--no-mixed"]) == 0
    summary = open(os.path.join(out, "summary.md")).read()
    assert "participants analysed: 2" in summary
    assert "## Attention checks" in summary and "1 failed (more than the allowed failures): P01" in summary


def test_the_page_needs_the_token(study):
    d = new_browser()
    try:
        d.get(study["server"].local_url("/"))
        assert "access token" in d.page_source
    finally:
        d.quit()
