"""The comparison page /compare in real headless Chromium, against the real app.

A rater answers pairs by click and by key; each answer must name the photo that
was on the side chosen (the page places the new trial left or right per pair), a
reload shows the pair again and never counts an answer twice, and a pair the run
has closed is refused on the page. `PairControls` records what reaches the optimizer's
side, a real ComparisonCollector.
"""

import os

import cv2
import numpy as np
import pytest

from borfeo_ros.run.comparisons_collector import ComparisonsTimedOut
from borfeo_web.access import resolve_access
from borfeo_web.console import EventHub, connect, make_console_app
from borfeo_web.server import WebServer
from borfeo_web.state import ConsoleState
from pair_controls import PairControls
from test_web_api import trial
from web_browser import new_browser, text, wait_for

SHOTS = os.environ.get("BORFEO_SHOTS")      # a folder: keep the screenshots there (docs/images takes them)
N_TRIALS = 10
TABLET = {"portrait": (768, 1024), "landscape": (1024, 768)}
PROTOTYPES = ("sadness", "happiness", "surprise", "anger", "fear", "disgust")


def face_photos(folder, n):
    """The simulated face in n poses (the six prototypes in turn, each varied), as a run
    keeps its trials' frames."""
    from borfeo_ros.robot.expressions import ExpressionLibrary
    from borfeo_ros.robot.robot_file import load_robot
    from borfeo_ros.simface import FaceRenderer
    from helpers import EXPRESSIONS, NIKOLA
    robot = load_robot(NIKOLA)
    library = ExpressionLibrary(robot, EXPRESSIONS)
    face = FaceRenderer(robot, noise=1.0, lighting_jitter=0.0, head_motion=0.0)
    rng = np.random.default_rng(3)
    os.makedirs(os.path.join(folder, "images"))
    for i in range(n):
        pose = np.asarray(library.get(PROTOTYPES[i % len(PROTOTYPES)]), dtype=float)
        values = np.clip(pose + rng.normal(0, 15, pose.shape), 0, 255).astype(int).tolist()
        assert cv2.imwrite(os.path.join(folder, "images", "trial_%03d.png" % i), face.render(values, seed=i))


def tablet_size(driver, name):
    """The page's viewport as a tablet's, in CSS pixels (a window's size would include its frame)."""
    width, height = TABLET[name]
    driver.execute_cdp_cmd("Emulation.setDeviceMetricsOverride",
                           {"width": width, "height": height, "deviceScaleFactor": 1, "mobile": True})


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    """A run directory with the trials' photos (rendered once for the module's tests)."""
    folder = str(tmp_path_factory.mktemp("run"))
    face_photos(folder, N_TRIALS)
    return folder


@pytest.fixture
def site(run_dir):
    state = ConsoleState()
    controls = PairControls(state)
    hub = EventHub(interval=0.05)
    server = WebServer(make_console_app(state, controls, hub), resolve_access("127.0.0.1", 0),
                       shutdown_timeout=0.5).start()
    connect(state, server, hub)
    state.run_started("sadness", N_TRIALS, "action")
    state.set_run_dir(run_dir)
    browser = new_browser()
    yield server, state, controls, browser
    browser.quit()
    server.stop()


def shot(driver, tmp_path, name):
    driver.save_screenshot(str(tmp_path / name))
    if SHOTS:
        driver.save_screenshot(os.path.join(SHOTS, name))


def shows_pair(driver, trial, other):
    """Until the page shows (trial, other) with both photos loaded; the trial shown on the left."""
    wait_for(driver, lambda d: text(d, "pair-title") == "Trial %d and trial %d" % (trial, other)
             and d.execute_script("return ['left-img', 'right-img'].every(function (id) { const i = "
                                  "document.getElementById(id); return i.complete && i.naturalWidth > 0; })"),
             message="pair %d, %d: %s" % (trial, other, text(driver, "pair-title")))
    srcs = [driver.find_element("id", side + "-img").get_attribute("src") for side in ("left", "right")]
    shown = [int(s.split("/api/trials/")[1].split("/")[0]) for s in srcs]
    assert sorted(shown) == sorted([trial, other]), srcs
    return shown[0]


def act(driver, how):
    if how.startswith("key:"):
        from selenium.webdriver.common.action_chains import ActionChains
        ActionChains(driver).send_keys(how[4:]).perform()
    else:
        driver.find_element("id", "choose-" + how).click()


def buttons_enabled(driver):
    return [driver.find_element("id", "choose-" + s).is_enabled() for s in ("left", "right", "tie")]


@pytest.mark.slow
def test_each_answer_names_the_photo_on_the_side_chosen_and_a_reload_never_doubles_it(site, tmp_path):
    from selenium.webdriver.common.keys import Keys
    server, state, controls, tablet = site
    for i in (0, 1):
        state.add_trial(dict(trial(i, 0.2), image="images/trial_%03d.png" % i))
    tablet_size(tablet, "portrait")
    tablet.get(server.local_url("/compare"))
    wait_for(tablet, lambda d: text(d, "conn") == "live")
    tablet.find_element("id", "rater-id").send_keys("R1")
    tablet.find_element("id", "rater-save").click()
    wait_for(tablet, lambda d: text(d, "who") == "rater R1")
    pairs = [((2, 0), "left"), ((3, 1), "right"), ((4, 0), "tie"), ((5, 2), "key:" + Keys.ARROW_RIGHT),
             ((6, 1), "key:1"), ((7, 3), "key:3")]
    placements = []
    for k, ((t, o), how) in enumerate(pairs):
        controls.open(t, o, min_raters=2, timeout_s=120.0)
        left = shows_pair(tablet, t, o)
        placements.append(left == t)
        assert text(tablet, "question") == "Which face looks more sad?"
        assert text(tablet, "countdown").startswith("2 more raters needed, ")
        if k == 0:
            shot(tablet, tmp_path, "web_compare_portrait.png")
            tablet_size(tablet, "landscape")
            shows_pair(tablet, t, o)
            shot(tablet, tmp_path, "web_compare_landscape.png")
        act(tablet, how)
        side = {"key:1": "left", "key:" + Keys.ARROW_RIGHT: "right", "key:3": "tie"}.get(how, how)
        want = "tie" if side == "tie" else ("trial" if (left == t) == (side == "left") else "other")
        wait_for(tablet, lambda d: len(controls.counted) == k + 1, message="answer %d" % k)
        assert controls.counted[-1] == (t, o, "R1", want), (how, left)
        wait_for(tablet, lambda d: "Counted" in text(d, "pair-msg") and not any(buttons_enabled(d)))
        state.add_trial(dict(trial(t, 0.3), image="images/trial_%03d.png" % t))
    # The pairs above put the new trial on each side: both mappings were tested.
    assert set(placements) == {True, False}, placements
    # A reload shows the pair again; the rater is among those who answered: nothing to send.
    tablet.refresh()
    assert shows_pair(tablet, 7, 3) in (7, 3)
    wait_for(tablet, lambda d: "already answered" in text(d, "pair-msg"))
    assert not any(buttons_enabled(tablet))
    calls = len(controls.calls)
    act(tablet, "key:2")

    # A page that has not heard of its own answer (reloaded before the event came) sends it
    # again: the run refuses the duplicate, the page says so, and it is counted once.
    controls.open(8, 4)
    shows_pair(tablet, 8, 4)
    controls.publish = False
    assert calls == len(controls.calls)      # the key press on the answered pair sent nothing
    act(tablet, "tie")
    wait_for(tablet, lambda d: len(controls.counted) == len(pairs) + 1)
    tablet.refresh()
    shows_pair(tablet, 8, 4)
    wait_for(tablet, lambda d: all(buttons_enabled(d)))
    act(tablet, "left")
    wait_for(tablet, lambda d: "already answered" in text(d, "pair-msg"), message=text(tablet, "pair-msg"))
    assert [c for c in controls.counted if c[:2] == (8, 4)] == [(8, 4, "R1", "tie")]
    assert controls.calls[-1][:3] == (8, 4, "R1")

    # A pair the run has closed while the page still shows it (its event not yet here) is refused.
    controls.close()
    tablet.find_element("id", "rater-change").click()
    tablet.find_element("id", "rater-id").send_keys("R2")
    tablet.find_element("id", "rater-save").click()
    shows_pair(tablet, 8, 4)
    act(tablet, "right")
    wait_for(tablet, lambda d: "no longer open" in text(d, "pair-msg"), message=text(tablet, "pair-msg"))
    assert "finished" in text(tablet, "pair-msg") and not any(buttons_enabled(tablet))
    assert [c for c in controls.counted if c[2] == "R2"] == []
    shot(tablet, tmp_path, "web_compare_refused.png")

    # A pair too few raters answered in time: the page says it is not counted.
    controls.publish = True
    controls.open(9, 5, timeout_s=0.2)
    shows_pair(tablet, 9, 5)
    with pytest.raises(ComparisonsTimedOut):
        controls.collector.wait_for(9)
    wait_for(tablet, lambda d: "Trial 9's pair closed before enough raters had answered" in text(d, "pair-msg"),
             message=text(tablet, "pair-msg"))
    assert not tablet.find_element("id", "pair").is_displayed()


def test_the_rating_page_and_the_console_point_raters_to_compare(site, tmp_path):
    server, state, controls, browser = site
    state.set_links(server.access.links(server.port))
    state.add_trial(dict(trial(0, -0.35), image="images/trial_000.png"))   # a utility below 0
    controls.open(1, 0)
    browser.get(server.local_url("/rate"))
    wait_for(browser, lambda d: d.find_element("id", "compare-note").is_displayed())
    assert "looks more sad: answer on the comparison page" in browser.find_element("id", "compare-note").text
    browser.find_element("css selector", "#compare-note a").click()
    wait_for(browser, lambda d: d.current_url.endswith("/compare") and text(d, "conn") == "live")
    browser.get(server.local_url("/"))
    wait_for(browser, lambda d: d.find_element("id", "compare-link").is_displayed())
    assert not browser.find_element("id", "rate-link").is_displayed()
    wait_for(browser, lambda d: text(d, "run-ratings").startswith(
        "trial 1 and trial 0 await comparisons: 0 of 1 raters"), message=text(browser, "run-ratings"))
    assert text(browser, "tablet-title") == "The raters' tablet: comparisons"
    assert text(browser, "rate-url").endswith("/compare")
    shot(browser, tmp_path, "web_console_compare.png")
