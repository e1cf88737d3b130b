"""The rating-study questionnaire in real headless Chromium: two participants, one stops and resumes;
a reload continues the same participant, and a new one is made only when asked for.

The ratings file must hold exactly what was clicked, in the participants'
orders, and analyze_ratings must run on it.
"""

import csv
import os

import numpy as np
import pytest

from borfeo_ros.analysis.studies import ratings as R
from borfeo_ros.analysis.studies import stimuli as X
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


def open_consent(driver, url=None):
    """Open (or, without ``url``, reload) the page; returns once the consent page shows its code note."""
    if url:
        driver.get(url)
    else:
        driver.refresh()
    wait_for(driver, lambda d: visible(d, "consent-page") and by_id(d, "code-note").text, message="consent page")
    assert not by_id(driver, "start").is_enabled() and not by_id(driver, "new-participant").is_enabled()
    by_id(driver, "consent-agree").click()


def open_and_start(driver, url, code="", new=False):
    """Consent, then Start with ``code`` typed in (or the code the browser keeps), or a confirmed new participant."""
    open_consent(driver, url)
    if new:
        by_id(driver, "new-participant").click()
        wait_for(driver, lambda d: visible(d, "new-confirm"))
        by_id(driver, "new-yes").click()
    else:
        if code:
            by_id(driver, "code").clear()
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
        open_and_start(a, study["url"], new=True)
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
        open_and_start(b, study["url"], new=True)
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


@pytest.mark.slow
def test_a_reload_continues_the_same_participant(study, tmp_path):
    """The code field showed a grey placeholder P01 after a reload, and Start made a new participant (P03)."""
    store = study["store"]
    rater = Rater(seed=3, plans=store.plans)
    d = new_browser()
    try:
        d.set_window_size(900, 700)
        open_consent(d, study["url"])
        assert by_id(d, "code").get_attribute("value") == ""
        assert not by_id(d, "start").is_enabled()                # no code: Start is not a new participant
        open_and_start(d, study["url"], new=True)
        assert by_id(d, "my-code").text == "P01"
        by_id(d, "begin").click()
        rater.answer(d, "P01", 2)                                # two faces; the next page is a check

        open_consent(d)                                          # the reload
        code = by_id(d, "code")
        assert code.get_attribute("value") == "P01" and not code.get_attribute("placeholder")
        assert "keeps the code P01 (2 of 6 faces rated)" in by_id(d, "code-note").text
        d.save_screenshot(str(tmp_path / "study_resume.png"))
        by_id(d, "start").click()
        wait_for(d, lambda d: visible(d, "instructions-page"))
        assert by_id(d, "my-code").text == "P01" and visible(d, "resume-note")
        by_id(d, "begin").click()
        rater.answer(d, "P01", 1)                                # P01's next page, the check
        assert store.started == {"P01"}

        open_consent(d)
        by_id(d, "new-participant").click()
        wait_for(d, lambda d: visible(d, "new-confirm"))
        assert "stay with P01" in by_id(d, "new-confirm-text").text
        d.save_screenshot(str(tmp_path / "study_new_confirm.png"))
        by_id(d, "new-cancel").click()
        assert not visible(d, "new-confirm") and by_id(d, "code").get_attribute("value") == "P01"
        assert store.started == {"P01"}
        by_id(d, "new-participant").click()
        by_id(d, "new-yes").click()
        wait_for(d, lambda d: visible(d, "instructions-page"))
        assert by_id(d, "my-code").text == "P02"
        open_consent(d)
        assert by_id(d, "code").get_attribute("value") == "P02"  # the browser now keeps the new code
    finally:
        d.quit()
    with open(store.sessions_path, newline="") as f:
        assert [(r["participant"], r["event"]) for r in csv.DictReader(f)] == [("P01", "started"),
                                                                              ("P02", "started")]
    with open(store.ratings_path, newline="") as f:
        assert {r["participant"] for r in csv.DictReader(f)} == {"P01"}


def test_the_page_needs_the_token(study):
    d = new_browser()
    try:
        d.get(study["server"].local_url("/"))
        assert "access token" in d.page_source
    finally:
        d.quit()
