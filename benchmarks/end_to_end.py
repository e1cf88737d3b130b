"""End-to-end seconds per trial on the simulated robot, through ROS.

Runs `roslaunch borfeo optimize.launch` (its own roscore on a spare port),
then splits each trial's time from trials.jsonl into move, settle,
capture + score, model (ask + tell) and logging, and projects the minutes
of a 100-trial run on the real robot.

    source tools/env.sh
    python benchmarks/end_to_end.py --trials 100 --settle 0
    python benchmarks/end_to_end.py --trials 100 --settle 0.5 --move 0.8   # the defaults

A plain script: it prints figures, it asserts nothing.
"""

import argparse
import datetime
import glob
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np


def run_launch(args, root):
    env = dict(os.environ, ROS_MASTER_URI="http://localhost:%d" % args.port)
    cmd = ["roslaunch", "-p", str(args.port), "borfeo", "optimize.launch", "emotion:=" + args.emotion,
           "n_trials:=%d" % args.trials, "settle:=%g" % args.settle, "runs_root:=" + root,
           "seed:=%d" % args.seed, "n_frames:=%d" % args.n_frames]
    sim_args = ["move_duration:=%g" % args.move] if args.move else []
    cmd += sim_args
    t0 = time.monotonic()
    with open(os.path.join(root, "launch.log"), "w") as log:
        proc = subprocess.run(cmd, env=env, stdout=log, stderr=subprocess.STDOUT, timeout=args.timeout)
    return time.monotonic() - t0, proc.returncode


def stats(values):
    v = np.asarray(values, dtype=float)
    return np.percentile(v, 50), np.percentile(v, 95), v.mean()


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--emotion", default="sadness")
    ap.add_argument("--trials", type=int, default=100)
    ap.add_argument("--settle", type=float, default=0.0)
    ap.add_argument("--move", type=float, default=0.0, help="move duration, s (0: the launch default)")
    ap.add_argument("--n-frames", type=int, default=3)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--port", type=int, default=11911)
    ap.add_argument("--timeout", type=float, default=1800)
    ap.add_argument("--real-move", type=float, default=0.8, help="the real robot's move, s (for the projection)")
    ap.add_argument("--real-settle", type=float, default=0.5)
    ap.add_argument("--real-fps", type=float, default=30.0)
    ap.add_argument("--analyze", metavar="RUNS_ROOT", help="only analyse the run already under RUNS_ROOT")
    args = ap.parse_args(argv)

    if args.analyze:
        root, wall, rc = args.analyze, float("nan"), 0
    else:
        root = tempfile.mkdtemp(prefix="borfeo_e2e_")
        wall, rc = run_launch(args, root)
    runs = glob.glob(os.path.join(root, args.emotion + "_*"))
    if not runs:
        print("no run directory was written (exit %d); see %s/launch.log" % (rc, root))
        return 1
    with open(os.path.join(runs[0], "trials.jsonl")) as f:
        trials = [json.loads(line) for line in f]
    tm = {k: [t["timings"].get(k, 0.0) for t in trials] for k in
          ("move", "settle", "score", "capture", "inference", "ask", "tell_previous", "log", "trial")}
    tm["round_trip"] = [s - c - i for s, c, i in zip(tm["score"], tm["capture"], tm["inference"])]
    # The neutral return overlaps the GP fit; its wait is the rest of the cycle.
    stamps = [t["stamp"] for t in trials]
    print("run: %s" % runs[0])
    print("launch wall time (incl. start-up and shut-down): %.1f s, exit %d" % (wall, rc))
    print("trials: %d (%d failed)" % (len(trials), sum(t["status"] != "ok" for t in trials)))
    print()
    print("%-28s %8s %8s %8s" % ("per trial", "p50 s", "p95 s", "mean s"))
    rows = [("move to the pose", tm["move"]), ("settle", tm["settle"]),
            ("capture + score (service)", tm["score"]), ("  capture: frames after settle", tm["capture"]),
            ("  score: decode + network", tm["inference"]), ("  service call, image copy", tm["round_trip"]),
            ("model: ask", tm["ask"]),
            ("model: tell (GP fit)", tm["tell_previous"][1:] or [0.0]), ("logging (PNG + fsync)", tm["log"]),
            ("trial, to the log line", tm["trial"])]
    for name, vals in rows:
        print("%-28s %8.3f %8.3f %8.3f" % ((name,) + stats(vals)))
    t0 = datetime.datetime.strptime(stamps[0], "%Y-%m-%dT%H:%M:%S.%fZ")
    t1 = datetime.datetime.strptime(stamps[-1], "%Y-%m-%dT%H:%M:%S.%fZ")
    cycle = (t1 - t0).total_seconds() / max(1, len(trials) - 1)
    print("%-28s %8.3f  (first to last trial / n)" % ("full cycle incl. neutral", cycle))
    # What the loop adds beyond the configured motion: each cycle between two
    # trials' log lines minus its two moves (out, back to neutral) and settle.
    times = [datetime.datetime.strptime(st, "%Y-%m-%dT%H:%M:%S.%fZ") for st in stamps]
    cycles = [(b - a).total_seconds() for a, b in zip(times, times[1:])]
    motion = [2 * m + s for m, s in zip(tm["move"][1:], tm["settle"][1:])]
    added = [c - m for c, m in zip(cycles, motion)]
    late = added[-20:]
    print("loop overhead beyond move+settle (cycle - 2 moves - settle), last 20 trials: p50 %.3f s, max %.3f s"
          % (np.median(late), np.max(late)))
    print("run time for %d trials (first to last trial): %.1f s = %.2f min"
          % (len(trials), (t1 - t0).total_seconds(), (t1 - t0).total_seconds() / 60))
    capture = args.n_frames / args.real_fps
    model = np.median(tm["ask"]) + np.median(tm["tell_previous"][1:] or [0.0])
    scoring = np.median(tm["inference"]) + np.median(tm["round_trip"])
    real = 2 * args.real_move + args.real_settle + capture + scoring + np.median(tm["log"]) + max(
        0.0, model - args.real_move)
    print("projected real robot (move %.1f s each way, settle %.1f s, %d frames at %.0f fps): %.2f s/trial, "
          "%.1f min per 100 trials" % (args.real_move, args.real_settle, args.n_frames, args.real_fps,
                                       real, real * 100 / 60))
    return 0


if __name__ == "__main__":
    sys.exit(main())
