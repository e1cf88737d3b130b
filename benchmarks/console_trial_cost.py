#!/usr/bin/env python3
"""What one trial costs the console, at trial 1, 10, 100 and 300 of a run (no ROS).

A plain script, not a test. It feeds the console's state code what web_node
feeds it for each Trial message: the optimizer's record is appended to a
run's trials.jsonl first (as the loop does, fsynced; not timed), then the
timed part is `TrialFeed.trial` (the trial from its message, plus the lines
of trials.jsonl written since the last read: all web_node's callback does)
and what the server does for
the event that follows (`ConsoleState.live()` and `trials_since`). The
records are the size of a rated trial's (35 values, scores, ratings, the
machine and human parts: about 1.5 kB). Each repeat is a fresh run directory;
the figure at trial n is the median over repeats of the median of the trials
n-2..n+2 (the five about it, fewer at the ends).

    .venv/bin/python benchmarks/console_trial_cost.py [--trials 300] [--repeats 15]
"""

import argparse
import os
import shutil
import statistics
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import common  # noqa: E402
from borfeo_ros.emotions import EMOTIONS  # noqa: E402
from borfeo_ros.run.trial_record import append_trial  # noqa: E402
from borfeo_web.rundir import TrialFeed  # noqa: E402
from borfeo_web.state import ConsoleState  # noqa: E402

AT = (1, 10, 100, 300)
WINDOW = 2


def record(index):
    """A trials.jsonl line of a rated trial (objective: a mapped rating)."""
    objective = ((index * 37) % 100) / 100.0
    scores = {e: round(0.01 * ((index + n) % 7), 4) for n, e in enumerate(EMOTIONS)}
    return {
        "index": index, "phase": "initial" if index < 7 else "model", "emotion": "sadness",
        "params": [(index * k) % 200 - 100 for k in range(12)], "values": [(index * k) % 256 for k in range(35)],
        "measured": [(index * k + 1) % 256 for k in range(35)],
        "arrival": {"feedback": True, "seconds": 0.41, "max_error": 2.0},
        "scores": scores, "objective": objective, "face_found": True, "status": "ok", "failure": None,
        "failure_cause": None, "image": "images/trial_%04d.png" % index, "backend": "minixception 1.0",
        "stamp": "2026-12-20T18:00:00.000000Z",
        "timings": {"ask": 0.05, "move": 0.4, "settle": 0.3, "capture": 0.2, "score": 0.1, "log": 0.01, "trial": 1.2},
        "ratings": [{"rater": "R%d" % r, "ratings": {"sadness": 1 + (index + r) % 7},
                     "time": "2026-12-20T18:00:01.000000Z"} for r in range(2)],
        "human": {"emotions": ["sadness"], "summary": {"sadness": {"mean": 4.5, "sd": 0.707, "n": 2}},
                  "scores": {"sadness": objective}, "weight": 1.0},
        "machine": {"scores": scores, "face_found": True, "backend": "minixception 1.0"},
    }


def message(rec, run_dir, best, n_trials):
    """The trial web_node makes of the Trial message of `rec` (trial_from_msg)."""
    return {"index": rec["index"], "n_trials": n_trials, "emotion": rec["emotion"], "run_dir": run_dir,
            "image": rec["image"], "phase": rec["phase"], "status": "ok", "failure": None, "failure_cause": None,
            "objective": rec["objective"], "best_objective": best[0], "best_index": best[1],
            "values": rec["values"], "scores": rec["scores"], "face_found": True}


def one_run(n_trials, root):
    """Seconds per trial of one run of `n_trials`, in a fresh run directory under `root`."""
    run_dir = tempfile.mkdtemp(prefix="sadness_", dir=root)
    state = ConsoleState()
    feed = TrialFeed(state)
    state.run_update("starting", emotion="sadness", n_trials=n_trials, source="goal")
    state.run_update("running", run_dir=run_dir)
    feed.follow(run_dir)
    path, best, seconds = os.path.join(run_dir, "trials.jsonl"), (float("-inf"), 0), []
    for i in range(n_trials):
        rec = record(i)
        append_trial(path, rec)
        if rec["objective"] > best[0]:
            best = (rec["objective"], i)
        msg = message(rec, run_dir, best, n_trials)
        t0 = time.perf_counter()
        feed.trial(msg)
        state.live()
        state.trials_since(i)
        seconds.append(time.perf_counter() - t0)
    assert state.trial_count() == n_trials and state.trial(n_trials - 1)["ratings"]
    shutil.rmtree(run_dir)
    return seconds


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--trials", type=int, default=300)
    ap.add_argument("--repeats", type=int, default=15)
    args = ap.parse_args()
    at = [n for n in AT if n <= args.trials]
    root = tempfile.mkdtemp(prefix="borfeo_console_")
    try:
        runs = [one_run(args.trials, root) for _ in range(args.repeats)]
    finally:
        shutil.rmtree(root, ignore_errors=True)
    print("console cost per trial (TrialFeed.trial + live() + trials_since), %d trials x %d repeats"
          % (args.trials, args.repeats))
    print("machine: %s" % (common.machine(),))
    print("%8s  %12s  %12s" % ("trial", "median (ms)", "max (ms)"))
    for n in at:
        lo, hi = max(0, n - 1 - WINDOW), min(args.trials, n + WINDOW)
        per_run = [statistics.median(r[lo:hi]) for r in runs]
        print("%8d  %12.3f  %12.3f" % (n, 1000 * statistics.median(per_run), 1000 * max(per_run)))
    total = [sum(r) for r in runs]
    print("whole run: %.1f ms (median of %d)" % (1000 * statistics.median(total), len(total)))


if __name__ == "__main__":
    main()
