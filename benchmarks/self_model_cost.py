#!/usr/bin/env python3
"""What the self-model of the face costs, and what it predicts (run/self_model.py; no ROS).

A plain script, not a test. The trials are the simulated Nikola's (common.BlackBox:
the rendered face, camera noise, the minixception scorer, the face box locked as a
fixed-head robot's run locks it): half uniform poses over the symmetric space, half
poses around the six prototypes (what babbling and earlier runs of every emotion
leave under a runs root). For each size (default 100, 300 and 1,000 trials, the
first that many of one set) it times the fit (the shared hyperparameters and the
posterior), a prediction of the seven scores with their uncertainty for a batch of
poses, and the search for each emotion's predicted best; and it prints per emotion
the predicted best reachable score with its 90% interval, the best trial the data
holds, and the simulated face's re-scored mean at the predicted best pose (five
frames), a check on the model; and, fitted on 80% of the largest set, how often the
other 20% fall inside their 90% intervals.

    .venv/bin/python benchmarks/self_model_cost.py [--sizes 100,300,1000] [--repeats 3]
    .venv/bin/python benchmarks/self_model_cost.py --write-runs /tmp/sim_runs   # a simulated runs root too

``--write-runs DIR`` also writes the trials as run directories (one per prototype's
emotion and one "babble" sadness run of the uniform poses, run.yaml as the runner
writes its keys) for `rosrun borfeo self_model --runs-root DIR`.
"""

import argparse
import json
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import common  # noqa: E402

common.single_thread()

import numpy as np  # noqa: E402

from borfeo_ros.emotions import EMOTIONS  # noqa: E402
from borfeo_ros.run.self_model import SelfModel  # noqa: E402

PROTOTYPED = ("anger", "disgust", "fear", "happiness", "sadness", "surprise")


def simulated_trials(box, library, n, seed=0):
    """(params (n, d), scores (n, 7), source per trial): n scored poses of the simulated face,
    frames without a face dropped (drawn again)."""
    rng = np.random.default_rng(seed)
    space = box.space
    lo = np.array([b[0] for b in space.bounds], float)
    hi = np.array([b[1] for b in space.bounds], float)
    protos = {e: np.array(space.from_values(library.get("prototype_" + e)), float) for e in PROTOTYPED}
    params, scores, source = [], [], []
    k = 0
    while len(params) < n:
        k += 1
        if k % 2:
            p, src = rng.uniform(lo, hi), "uniform"
        else:
            src = PROTOTYPED[(k // 2) % len(PROTOTYPED)]
            p = protos[src] + rng.normal(0.0, 0.15, len(lo)) * (hi - lo)
        p = [int(v) for v in np.clip(np.rint(p), lo, hi)]
        s, found = box.scores(space.to_values(p), seed=1000 * seed + k)
        if found:
            params.append(p)
            scores.append(list(map(float, s)))
            source.append(src)
    return np.array(params), np.array(scores), source


def timed(fn, repeats):
    """(median seconds, last result) of `repeats` calls of fn()."""
    times, out = [], None
    for _ in range(repeats):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return float(np.median(times)), out


def write_runs(root, box, params, scores, source):
    """The trials as run directories under `root`, one per source (uniform: a 'sadness' run)."""
    from borfeo_ros.run.trial_log import RunLog
    from borfeo_ros.run.trial_record import new_trial
    robot = box.robot
    dirs = []
    for src in sorted(set(source)):
        emotion = "sadness" if src == "uniform" else src
        config = {"emotion": emotion, "space": "symmetric", "antagonists": "signed", "objective": "target",
                  "face_lock": "auto", "prior": "none",
                  "robot": {"name": robot.name, "file": robot.source, "sha256": robot.sha256},
                  "scorer": {"backend": box.backend.name, "version": str(getattr(box.backend, "version", ""))},
                  "started": time.strftime("%Y-%m-%dT%H:%M:%S%z"), "simulated": "benchmarks/self_model_cost.py"}
        log = RunLog.open_new(root, emotion + ("_babble" if src == "uniform" else ""), config)
        i = 0
        for p, s, from_ in zip(params, scores, source):
            if from_ != src:
                continue
            log.append(new_trial(i, "initial", emotion, p, box.space.to_values(list(p)), s,
                                 float(s[EMOTIONS.index(emotion)]), backend=box.backend_name))
            i += 1
        dirs.append(log.run_dir)
    return dirs


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sizes", default="100,300,1000", help="numbers of trials to fit on (comma separated)")
    ap.add_argument("--repeats", type=int, default=3, help="timed repeats of each fit and prediction (median)")
    ap.add_argument("--batch", type=int, default=1000, help="poses per timed prediction")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--write-runs", default="", help="also write the trials as run directories under this folder")
    ap.add_argument("--json", default="", help="write the figures to this file too")
    args = ap.parse_args(argv)
    sizes = sorted(int(s) for s in args.sizes.split(","))

    box = common.BlackBox(lock_face_box=True)
    library = common.expression_library(box.robot)
    t = time.perf_counter()
    params, scores, source = simulated_trials(box, library, sizes[-1], args.seed)
    m = common.machine()
    print("%d simulated trials (%s, face box locked) in %.0f s; %s cores (%s), Python %s, git %s" % (
        len(params), box.backend_name, time.perf_counter() - t, m["nproc"], m["cpu"], m["python"], m["git"]))
    if args.write_runs:
        for d in write_runs(args.write_runs, box, params, scores, source):
            print("wrote", d)

    rng = np.random.default_rng(args.seed + 1)
    batch = np.array([[int(rng.integers(lo, hi + 1)) for lo, hi in box.space.bounds] for _ in range(args.batch)])
    figures = {"machine": common.machine(), "scorer": box.backend_name, "sizes": {}}
    print("\n%6s %9s %13s %11s" % ("trials", "fit (s)", "predict (s)", "best (s)"))
    for n in sizes:
        fit_s, model = timed(lambda: SelfModel(params[:n], scores[:n], box.space.bounds, seed=args.seed),
                             args.repeats)
        pred_s, _ = timed(lambda: model.predict(batch), args.repeats)
        best_s, best = timed(lambda: model.best(seed=args.seed), 1)
        figures["sizes"][n] = {"fit_s": fit_s, "predict_s": pred_s, "predict_batch": args.batch, "best_s": best_s,
                               "hyperparameters": model.hyperparameters(), "best": best}
        print("%6d %9.2f %13.3f %11.2f   (predict: %d poses, seven scores and their sd)" % (
            n, fit_s, pred_s, best_s, args.batch))
    n = sizes[-1]
    best = figures["sizes"][n]["best"]
    print("\npredicted best reachable score per emotion (%d trials; median and 90%% interval of a trial "
          "there; the best trial seen; the face re-scored there, mean of 5 frames):" % n)
    for e in EMOTIONS:
        b = best[e]
        again = [box.scores(box.space.to_values(b["params"]), seed=900000 + j)[0][EMOTIONS.index(e)]
                 for j in range(5)]
        b["rescored"] = float(np.mean(again))
        print("  %-9s %.3f [%.3f, %.3f]   best trial %.3f   re-scored %.3f" % (
            e, b["score"], b["low"], b["high"], b["best_trial"], b["rescored"]))
    # Held out: fitted on 80% of the trials, how often the other 20% fall in their 90% interval.
    pick = np.random.default_rng(args.seed + 2).permutation(n)
    test, train = pick[: n // 5], pick[n // 5:]
    held = SelfModel(params[train], scores[train], box.space.bounds, seed=args.seed)
    med, lo, hi = held.predict(params[test])
    y = np.clip(scores[test], held.warp.eps, 1.0 - held.warp.eps)      # the scale's floor: 0.0004 is 0.001
    figures["held_out"] = {}
    print("\nheld out (fitted on %d, %d others): share inside the 90%% interval, error of the median" % (
        len(train), len(test)))
    for i, e in enumerate(EMOTIONS):
        inside = float(np.mean((lo[:, i] <= y[:, i] + 1e-12) & (y[:, i] <= hi[:, i] + 1e-12)))
        rmse = float(np.sqrt(np.mean((med[:, i] - scores[test, i]) ** 2)))
        figures["held_out"][e] = {"inside_90": inside, "rmse": rmse}
        print("  %-9s inside %.2f   rmse %.3f" % (e, inside, rmse))
    if args.json:
        with open(args.json, "w") as f:
            json.dump(figures, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
