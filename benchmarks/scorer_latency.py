#!/usr/bin/env python3
"""Latency of the emotion scorer on 640x480 frames (a plain script, not a test).

Prints load time and p50/p95 per-frame latency of ``Backend.score`` (face
detection + crop + network) and of each stage alone, on one torch thread by
default. Frames: py-feat's sample smile photo placed in a 640x480 canvas
with a little noise added per frame so no cache can help.

    PYTHONPATH=src .venv/bin/python benchmarks/scorer_latency.py [--frames 200] [--threads 1]
"""

import argparse
import os
import sys
import time

import cv2
import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "src"))

from borfeo_ros.scoring import face_detect, make_backend  # noqa: E402
from borfeo_ros.scoring.samples import sample_photo  # noqa: E402


def sample_frame():
    img = cv2.imread(sample_photo("single_face.jpg"))
    frame = np.full((480, 640, 3), 90, np.uint8)
    face = cv2.resize(img, (420, 420), interpolation=cv2.INTER_AREA)
    frame[30:450, 110:530] = face
    return frame


def pct(times_s):
    a = np.asarray(times_s) * 1000.0
    return "p50 %6.2f ms  p95 %6.2f ms  max %6.2f ms" % (np.percentile(a, 50), np.percentile(a, 95), a.max())


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--frames", type=int, default=200)
    ap.add_argument("--threads", type=int, default=1, help="torch.set_num_threads (default 1)")
    ap.add_argument("--backend", default="minixception")
    args = ap.parse_args()
    cv2.setNumThreads(1)

    t0 = time.perf_counter()
    import torch  # noqa: F401  (import cost reported separately from model load)
    imp = time.perf_counter() - t0
    t0 = time.perf_counter()
    backend = make_backend(args.backend, num_threads=args.threads)
    load = time.perf_counter() - t0
    base = sample_frame()
    rng = np.random.RandomState(0)
    frames = [np.clip(base.astype(np.int16) + rng.randint(-3, 4, base.shape), 0, 255).astype(np.uint8)
              for _ in range(min(args.frames, 50))]

    for f in frames[:10]:  # warm-up
        backend.score(f)
    total, detect, net = [], [], []
    found = 0
    for i in range(args.frames):
        f = frames[i % len(frames)]
        t = time.perf_counter()
        r = backend.score(f)
        total.append(time.perf_counter() - t)
        found += r.face_found
        if args.backend == "minixception":
            t = time.perf_counter()
            gray = face_detect.to_gray(f)
            box = backend.detector.detect(gray)
            detect.append(time.perf_counter() - t)
            if box is not None:
                crop = face_detect.square_crop(gray, box, backend.margin, 64)
                t = time.perf_counter()
                backend.predict_crops(crop[None])
                net.append(time.perf_counter() - t)

    print("backend %s (%s), torch threads %d, %d frames of 640x480, face found in %d"
          % (backend.name, backend.version, args.threads, args.frames, found))
    print("import torch: %.3f s; backend construction (model load + detector): %.3f s" % (imp, load))
    print("score() total      :", pct(total))
    if detect:
        print("  gray+detect      :", pct(detect))
    if net:
        print("  network (1 crop) :", pct(net))
    if args.backend == "minixception" and found:
        fixed = make_backend(args.backend, face_box=backend.score(frames[0]).face_box)
        ts = []
        for i in range(args.frames):
            t = time.perf_counter()
            fixed.score(frames[i % len(frames)])
            ts.append(time.perf_counter() - t)
        print("score() with a fixed face_box (no detection):", pct(ts))


if __name__ == "__main__":
    main()
