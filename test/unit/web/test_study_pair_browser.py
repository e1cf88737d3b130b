"""The pairwise study page in real headless Chromium: keyboard and clicks, a reload resumes, a stale page is refused.

comparisons.csv must hold exactly the choices made, in the participant's
pairs.csv order, and analyze_ratings --mode pairwise must run on it.
"""

import csv
import os

import pytest

from borfeo_ros.analysis.studies import pair_study as PS
from borfeo_ros.analysis.studies import ratings as R
from borfeo_ros.analysis.studies import stimuli as X
from borfeo_web.access import resolve_access
from borfeo_web.pair_store import PairStore
from borfeo_web.server import WebServer
from borfeo_web.study import make_app
from test_stimuli import make_prototypes, make_run
from test_study_browser import by_id, open_and_start, open_consent, visible
from web_browser import new_browser, wait_for

TOKEN = "pair-token-1234"
SHOTS = os.environ.get("BORFEO_SHOTS")      # a folder: keep the screenshots there (docs/images takes them)


@pytest.fixture
def study(tmp_path):
    runs = [make_run(tmp_path / "runs", e, seed=j) for j, e in enumerate(["sadness", "fear"])]
    export = str(tmp_path / "export")
    X.export_stimuli(runs, export, prototypes=make_prototypes(tmp_path, ["sadness", "fear"]), k=1, n_participants=3,
                     seed=1, crop="frame")
    PS.write_pair_design(export)
    if SHOTS:
        face_pictures(export)
    store = PairStore(export)
    server = WebServer(make_app(store), resolve_access("127.0.0.1", 0, TOKEN)).start()
    yield dict(store=store, server=server, export=export, url=server.local_url("/") + "?token=" + TOKEN)
    server.stop()


def face_pictures(export):
    """For the docs' screenshots: the simulated face in random poses in place of the tests' noise images."""
    import cv2
    import numpy as np

    from borfeo_ros.robot.robot_file import load_robot
    from borfeo_ros.simface import FaceRenderer
    repo = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
    robot = load_robot(os.path.join(repo, "config", "nikola.yaml"))
    face = FaceRenderer(robot, noise=1.0, lighting_jitter=0.0, head_motion=0.0)
    rng = np.random.default_rng(4)
    neutral = np.asarray(robot.neutral, dtype=float)
    for r in PS.load_manifest(os.path.join(export, "manifest.csv")).itertuples():
        values = np.clip(neutral + rng.normal(0, 70, neutral.shape), 0, 255).astype(int).tolist()
        img = face.render(values, seed=1)
        h, w = img.shape[:2]
        side = min(h, w)
        crop = img[(h - side) // 2:(h + side) // 2, (w - side) // 2:(w + side) // 2]
        assert cv2.imwrite(os.path.join(export, r.image), cv2.resize(crop, (400, 400)))


def shot(driver, tmp_path, name):
    driver.save_screenshot(str(tmp_path / name))
    if SHOTS:
        driver.save_screenshot(os.path.join(SHOTS, name))


def wait_pair(driver, item):
    """Until the page shows ``item`` (a PairItem) with both photos loaded and the buttons enabled."""
    wait_for(driver, lambda d: visible(d, "pair-page") and by_id(d, "pair").get_attribute("data-ready") == "1" and
             by_id(d, "pair").get_attribute("data-position") == str(item.position) and
             by_id(d, "choose-tie").is_enabled(), message="pair %d" % item.position)
    assert by_id(driver, "img-left").get_attribute("data-stimulus") == item.stimulus_a
    assert by_id(driver, "img-right").get_attribute("data-stimulus") == item.stimulus_b
    adjective = {"sadness": "sad", "fear": "afraid"}[item.target]
    assert by_id(driver, "pair-question").text == "Which face looks more %s?" % adjective


def press(driver, key):
    from selenium.webdriver.common.action_chains import ActionChains
    ActionChains(driver).send_keys(key).perform()


@pytest.mark.slow
def test_keyboard_and_clicks_a_reload_resumes_and_a_stale_page_is_refused(study, tmp_path):
    from selenium.webdriver.common.keys import Keys
    store = study["store"]
    plan = store.plans["P01"]
    assert len(plan) == 6                                         # 3 stimuli per emotion: 3 pairs each
    answers = []                                                  # (position, choice as stored)
    d = new_browser()
    try:
        d.set_window_size(1024, 768)                              # a tablet held sideways
        open_and_start(d, study["url"], new=True)
        assert by_id(d, "my-code").text == "P01"
        by_id(d, "begin").click()
        wait_pair(d, plan[0])
        shot(d, tmp_path, "study_pair.png")
        # Side by side, each taking most of the screen's height, and every control on screen without scrolling.
        view_w, view_h = d.execute_script("return [window.innerWidth, window.innerHeight]")
        left, right = by_id(d, "img-left").rect, by_id(d, "img-right").rect
        assert left["height"] >= 0.55 * view_h and right["height"] == left["height"]
        assert abs(left["y"] - right["y"]) < 1 and left["x"] + left["width"] < right["x"] < view_w
        for b in ("choose-left", "choose-tie", "choose-right", "pair-stop"):
            r = by_id(d, b).rect
            assert r["y"] + r["height"] <= view_h, b
        press(d, Keys.ARROW_LEFT)
        answers.append((plan[0].position, "a"))
        wait_pair(d, plan[1])
        by_id(d, "pick-right").click()                            # a tap on the right face
        answers.append((plan[1].position, "b"))
        wait_pair(d, plan[2])
        press(d, Keys.SPACE)                                      # about the same
        answers.append((plan[2].position, "tie"))
        wait_pair(d, plan[3])
        by_id(d, "choose-tie").click()
        answers.append((plan[3].position, "tie"))
        wait_pair(d, plan[4])

        open_consent(d)                                           # the reload
        assert by_id(d, "code").get_attribute("value") == "P01"
        assert "keeps the code P01 (4 of 6 pairs answered)" in by_id(d, "code-note").text
        by_id(d, "start").click()
        wait_for(d, lambda d: visible(d, "instructions-page"))
        assert visible(d, "resume-note")
        by_id(d, "begin").click()
        wait_pair(d, plan[4])                                     # continues at the first unanswered pair

        # A second browser as P01 shows the same pair; the first answers it, the second is out of date.
        e = new_browser()
        try:
            e.set_window_size(1024, 768)
            open_and_start(e, study["url"], code="P01")
            by_id(e, "begin").click()
            wait_pair(e, plan[4])
            press(d, Keys.ARROW_RIGHT)
            answers.append((plan[4].position, "b"))
            wait_pair(d, plan[5])
            by_id(e, "choose-left").click()
            wait_for(e, lambda e: visible(e, "error"), message="refusal")
            assert "was answered already" in by_id(e, "error").text
            wait_pair(e, plan[5])                                 # the page moved on to the pair that is next
            view_h = e.execute_script("return window.innerHeight")
            r = by_id(e, "choose-right").rect
            assert r["y"] + r["height"] <= view_h                 # the message does not push the buttons off screen
            shot(e, tmp_path, "study_pair_refused.png")
        finally:
            e.quit()
        by_id(d, "choose-right").click()
        answers.append((plan[5].position, "b"))
        wait_for(d, lambda d: visible(d, "done-page"), message="done")
        assert "every pair" in by_id(d, "done-text").text
    finally:
        d.quit()

    with open(store.comparisons_path, newline="") as f:
        rows = list(csv.DictReader(f))
    assert [(int(r["position"]), r["choice"]) for r in rows] == answers
    assert all(r["participant"] == "P01" for r in rows)
    assert [(r["stimulus_a"], r["stimulus_b"]) for r in rows] == [(i.stimulus_a, i.stimulus_b) for i in plan]
    out = str(tmp_path / "analysis")
    assert R.main([store.comparisons_path, "--mode", "pairwise", "-m", os.path.join(study["export"], "manifest.csv"),
                   "-o", out, "--no-plots"]) == 0
    assert "6 comparisons by 1 participants" in open(os.path.join(out, "summary.md")).read()
