#!/usr/bin/env python3
"""One rating study from runs to the report on the simulated face (what docs/analysis.md walks through).

A plain script, not a test (one thread; about two minutes). It

1. optimizes sadness, fear and happiness on the simulated face with the
   ROS-free rig (30 trials each; the run folders the optimizer writes);
2. renders the prototypes (`render_prototypes --frames`);
3. exports the stimuli (`export_stimuli`: 2 per emotion, face crops, the
   prototypes' scores computed);
4. serves the questionnaire (`rating_study`), screenshots it in headless
   Chromium and lets simulated participants answer through its HTTP API
   (their ratings follow the scorer's scores plus noise: a stand-in, not
   people);
5. analyses the ratings (`analyze_ratings`) and fits the human model
   (`fit_human_model`).

    .venv/bin/python benchmarks/study_walkthrough.py --out /tmp/bench/walkthrough [--docs]

--docs copies the screenshots and the confusion figure into docs/images/.
"""

import argparse
import json
import os
import shutil
import sys
import urllib.request

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import common  # noqa: E402  (inserts <repo>/src into sys.path)

common.single_thread()

import numpy as np  # noqa: E402

sys.path.insert(0, os.path.join(common.ROOT, "test", "unit"))
EMOTIONS_RUN = ("sadness", "fear", "happiness")


def make_runs(root, n_trials):
    from borfeo_ros.run.loop import OptimizationRun, RunSettings
    from borfeo_ros.run.optimizer import ExpressionOptimizer
    from borfeo_ros.run.results import best_record
    from borfeo_ros.run.trial_log import RunLog
    from borfeo_ros.scoring import make_backend
    from borfeo_ros.simface import FaceRenderer
    from borfeo_ros.simface.rig import InProcessRig
    robot, space = common.robot_and_space()
    lib = common.expression_library(robot)
    backend = make_backend("minixception", num_threads=1)
    for k, emotion in enumerate(EMOTIONS_RUN):
        config = {"emotion": emotion, "space": "symmetric", "antagonists": "signed", "seed": k, "n_initial": 10,
                  "robot": {"name": robot.name, "file": robot.source, "sha256": robot.sha256},
                  "scorer": {"backend": backend.name, "version": backend.version}}
        log = RunLog.open_new(root, emotion, config)
        rig = InProcessRig(robot, FaceRenderer(robot, **common.DEFAULT_CAMERA).render, backend)
        run = OptimizationRun(RunSettings(emotion=emotion, n_trials=n_trials, settle=0.0), space,
                              ExpressionOptimizer(space, n_initial=10, seed=k, n_seeds=1), rig, rig.score, log,
                              robot.neutral, seeds=[("prototype", lib.get("prototype_" + emotion))])
        state = run.run()
        log.write_best(best_record(state.trials, emotion, top_k=3, min_distance=60))
        print("run %s: %d trials" % (log.run_dir, len(state.trials)))


def screenshots(url, store, out):
    from selenium.webdriver.common.by import By

    from web_browser import new_browser, wait_for
    d = new_browser()
    shots = {}
    try:
        d.set_window_size(900, 1000)
        d.get(url)
        wait_for(d, lambda d: d.find_element(By.ID, "consent-page").is_displayed())
        d.find_element(By.ID, "consent-agree").click()
        shots["consent"] = os.path.join(out, "study_consent.png")
        d.save_screenshot(shots["consent"])
        d.find_element(By.ID, "new-participant").click()
        wait_for(d, lambda d: d.find_element(By.ID, "new-confirm").is_displayed())
        d.find_element(By.ID, "new-yes").click()
        wait_for(d, lambda d: d.find_element(By.ID, "instructions-page").is_displayed())
        d.find_element(By.ID, "begin").click()
        wait_for(d, lambda d: d.find_element(By.ID, "face-page").is_displayed())
        wait_for(d, lambda d: d.execute_script("return document.getElementById('face-img').complete"))
        for e, v in (("anger", 1), ("disgust", 2), ("fear", 3), ("happiness", 1)):
            d.find_element(By.ID, "r-%s-%d" % (e, v)).click()
        shots["face"] = os.path.join(out, "study_face.png")
        d.save_screenshot(shots["face"])
        # Nothing answered: a participant with part of the faces would be left out of fit_human_model's study.
        d.refresh()     # the browser keeps the code: the page continues this participant
        wait_for(d, lambda d: d.find_element(By.ID, "code-note").text)
        d.find_element(By.ID, "consent-agree").click()
        shots["resume"] = os.path.join(out, "study_resume.png")
        d.save_screenshot(shots["resume"])
    finally:
        d.quit()
    return shots


def simulated_participants(base, store, rng):
    """Everyone of orders.csv not started yet answers through the API; ratings = 1 + 6 * score + bias + noise."""
    from borfeo_ros.emotions import EMOTIONS

    def post(path, body):
        req = urllib.request.Request(base + path, data=json.dumps(body).encode(),
                                     headers={"Content-Type": "application/json"})
        with urllib.request.urlopen(req, timeout=10) as r:
            return json.loads(r.read())
    key = store.manifest.set_index("stimulus")
    for code in sorted(c for c in store.orders if c not in store.started):
        p = post("/api/start", {"participant": code})
        bias = rng.normal(0, 0.4)
        while p["next"] is not None:
            n = p["next"]
            s = np.array([float(key.loc[n["stimulus"], "score_" + e]) for e in EMOTIONS])
            s = np.nan_to_num(s)
            r = np.clip(np.rint(1 + 6 * s + bias + rng.normal(0, 0.9, 7)), 1, 7).astype(int)
            ratings = {e: int(v) for e, v in zip(EMOTIONS, r)}
            if n["kind"] == "attention":
                ratings[n["rated"]] = n["expected"] if rng.random() > 0.05 else 1
            p = post("/api/answer", dict(participant=p["participant"], stimulus=n["stimulus"], kind=n["kind"],
                                         ratings=ratings))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default="/tmp/bench/walkthrough")
    ap.add_argument("--trials", type=int, default=30)
    ap.add_argument("--participants", type=int, default=16)
    ap.add_argument("--docs", action="store_true", help="copy the pictures into docs/images/")
    args = ap.parse_args(argv)
    from borfeo_ros.analysis.studies import human_model_fit, ratings, stimuli
    from borfeo_ros.simface import prototypes
    from borfeo_web.access import resolve_access
    from borfeo_web.server import WebServer
    from borfeo_web.study import make_app
    from borfeo_web.study_store import StudyStore

    if os.path.exists(args.out):
        shutil.rmtree(args.out)
    runs, frames, export = (os.path.join(args.out, d) for d in ("runs", "prototypes", "study"))
    make_runs(runs, args.trials)
    assert prototypes.main(["--frames", frames, "--out", os.path.join(frames, "sheet.png"), "--score", "none"]) == 0
    assert stimuli.main([runs, "-p", frames, "-o", export, "-k", "2", "--min-trials", "20",
                         "--participants", str(args.participants), "--emotions", ",".join(EMOTIONS_RUN)]) == 0
    store = StudyStore(export, attention_every=5)
    with WebServer(make_app(store), resolve_access("127.0.0.1", 0, "walkthrough-token")) as server:
        url = server.local_url("/") + "?token=walkthrough-token"
        shots = screenshots(url, store, args.out)
        # the API calls below carry the token as a header
        opener = urllib.request.build_opener()
        opener.addheaders = [("Authorization", "Bearer walkthrough-token")]
        urllib.request.install_opener(opener)
        simulated_participants(server.local_url(""), store, np.random.default_rng(0))
    analysis = os.path.join(args.out, "analysis")
    assert ratings.main([store.ratings_path, "-m", os.path.join(export, "manifest.csv"), "-o", analysis,
                         "--on-incomplete", "drop"]) == 0
    assert human_model_fit.main([export, "-o", os.path.join(args.out, "human_model.json")]) == 0
    if args.docs:
        images = os.path.join(common.ROOT, "docs", "images")
        shutil.copyfile(shots["consent"], os.path.join(images, "study_consent.png"))
        shutil.copyfile(shots["face"], os.path.join(images, "study_face.png"))
        shutil.copyfile(shots["resume"], os.path.join(images, "study_resume.png"))
        shutil.copyfile(os.path.join(analysis, "confusion.png"), os.path.join(images, "study_confusion.png"))
    print("-> %s" % args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
