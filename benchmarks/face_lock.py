#!/usr/bin/env python3
"""Trials lost to "no face" and the per-frame cost: Haar cascade, mediapipe, a locked box.

A plain script, not a test. It re-films the poses an optimizer actually tried
(the trials of a sample_efficiency.py run, `<out>.jsonl`, with their own frame
seeds) and, per frame, asks:

  haar       the default detector (OpenCV Haar cascade, mini-Xception's): face found?
  mediapipe  mediapipe's BlazeFace short-range detector (in the mediapipe wheel
             the face-twin tool installs): face found? (detection only)
  locked     the box Haar finds on the neutral face before the run, used for
             every frame (the fixed-head robot's lock): never lost.

and times detection alone, and the whole `score()` with the detector and with
the locked box. On the frames where Haar finds the face it also reports how
much the locked box changes the score of the target emotion (the crop moves
by the detector's jitter), so the lock's effect on the objective is in view.

    .venv/bin/python benchmarks/face_lock.py /tmp/borfeo_bench/full.jsonl --methods borfeo_proto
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


def mediapipe_detector():
    try:
        from mediapipe.python.solutions import face_detection
    except ImportError as e:
        raise SystemExit("mediapipe is not installed (requirements-nodeps.txt): %s" % e)
    return face_detection.FaceDetection(model_selection=0, min_detection_confidence=0.5)


def main(argv=None):
    import cv2

    import sample_efficiency as se
    from borfeo_ros.run.objective import objective_value
    from borfeo_ros.scoring import face_detect, make_backend
    from borfeo_ros.scoring.face_lock import lock_box

    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("jsonl", help="a sample_efficiency.py <out>.jsonl")
    p.add_argument("--methods", default="borfeo", help="comma separated method specs to take trials from")
    p.add_argument("--max-frames", type=int, default=0, help="at most this many frames per emotion (0: all)")
    p.add_argument("--out", default=None, help="write the summary as JSON here")
    args = p.parse_args(argv)

    runs = [r for r in se.load_jsonl(args.jsonl) if r["method"] in args.methods.split(",")]
    if not runs:
        raise SystemExit("no runs of %s in %s" % (args.methods, args.jsonl))
    bb = common.BlackBox()
    neutral = [bb.backend.score(bb.face.render(list(bb.robot.neutral), seed=s)) for s in range(5)]
    box = lock_box(neutral)
    locked = make_backend("minixception", num_threads=1, face_box=box)
    mp_det = mediapipe_detector()
    detector = bb.backend.detector
    summary = {"jsonl": args.jsonl, "methods": args.methods, "locked_box": box, "emotions": {},
               "machine": common.machine(), "versions": common.versions("cv2", "mediapipe")}
    t_haar, t_mp, t_score, t_locked = [], [], [], []
    for emotion in sorted({r["emotion"] for r in runs}):
        frames = [(r, t) for r in runs if r["emotion"] == emotion for t in range(len(r["params"]))]
        if args.max_frames:
            frames = frames[:args.max_frames]
        lost_haar = lost_mp = lost_locked = 0
        diffs = []
        for r, t in frames:
            values = bb.space.to_values(r["params"][t])
            frame = bb.face.render(values, seed=se.frame_seed(emotion, r["seed"], t))
            gray = face_detect.to_gray(frame)
            t0 = time.perf_counter()
            found = detector.detect(gray) is not None
            t1 = time.perf_counter()
            mp_found = bool(mp_det.process(cv2.cvtColor(frame, cv2.COLOR_BGR2RGB)).detections)
            t2 = time.perf_counter()
            full = bb.backend.score(frame)
            t3 = time.perf_counter()
            lk = locked.score(frame)
            t4 = time.perf_counter()
            for times, dt in ((t_haar, t1 - t0), (t_mp, t2 - t1), (t_score, t3 - t2), (t_locked, t4 - t3)):
                times.append(dt)
            lost_haar += not found
            lost_mp += not mp_found
            lost_locked += not lk.face_found
            if full.face_found and lk.face_found:
                diffs.append(objective_value(lk.scores, emotion) - objective_value(full.scores, emotion))
        d = np.abs(np.array(diffs)) if diffs else np.array([np.nan])
        summary["emotions"][emotion] = {
            "frames": len(frames), "lost_haar": lost_haar, "lost_mediapipe": lost_mp, "lost_locked": lost_locked,
            "locked_minus_haar_p50": float(np.median(diffs)) if diffs else None,
            "abs_diff_p50": float(np.median(d)), "abs_diff_p95": float(np.percentile(d, 95))}
        e = summary["emotions"][emotion]
        print("%-9s %5d frames  lost: haar %3d (%.1f%%)  mediapipe %3d (%.1f%%)  locked %d   "
              "locked - haar P(target): median %+.3f, |.| p50 %.3f p95 %.3f"
              % (emotion, len(frames), lost_haar, 100.0 * lost_haar / len(frames), lost_mp,
                 100.0 * lost_mp / len(frames), lost_locked, e["locked_minus_haar_p50"] or 0.0,
                 e["abs_diff_p50"], e["abs_diff_p95"]), flush=True)
    ms = lambda a, q: 1000.0 * common.pct(a, q)  # noqa: E731
    summary["ms"] = {k: {"p50": ms(v, 50), "p95": ms(v, 95)} for k, v in
                     (("haar_detect", t_haar), ("mediapipe_detect", t_mp), ("score_haar", t_score),
                      ("score_locked", t_locked))}
    print("per frame (ms, p50 / p95): Haar detection %.1f / %.1f, mediapipe detection %.1f / %.1f, "
          "score() with Haar %.1f / %.1f, score() with the locked box %.1f / %.1f"
          % tuple(summary["ms"][k][q] for k in ("haar_detect", "mediapipe_detect", "score_haar", "score_locked")
                  for q in ("p50", "p95")))
    print("locked box %s (Haar on 5 neutral frames)" % box)
    if args.out:
        with open(args.out, "w") as f:
            json.dump(summary, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
