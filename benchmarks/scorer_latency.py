#!/usr/bin/env python3
"""Latency of the emotion scorer per backend and frame size (a plain script, not a test).

Prints load time and p50/p95 per-frame latency of ``Backend.score`` (face
detection + crop + network) and, for mini-Xception, of each stage alone, on
one torch thread by default. Frames: py-feat's sample smile photo placed in
a canvas of each size (the face 7/8 of the frame height, as in a framed
webcam shot), with a little noise per frame so no cache can help.

    .venv/bin/python benchmarks/scorer_latency.py [--frames 200] [--sizes 320x240,640x480,1280x720]

py-feat (its own venv; its weights cannot be downloaded here): time the real
loading and inference path on RANDOM weights (the networks' cost does not
depend on the weights; the scores mean nothing):

    .venv-pyfeat/bin/python benchmarks/scorer_latency.py --backend pyfeat --pyfeat-random-weights --frames 20
"""

import argparse
import atexit
import os
import shutil
import sys
import tempfile
import time

import cv2
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "src"))

from borfeo_ros.scoring import face_detect, make_backend  # noqa: E402
from borfeo_ros.scoring.samples import sample_photo  # noqa: E402


def sample_frame(width, height):
    img = cv2.imread(sample_photo("single_face.jpg"))
    frame = np.full((height, width, 3), 90, np.uint8)
    side = min(width, height * 7 // 8)
    face = cv2.resize(img, (side, side), interpolation=cv2.INTER_AREA)
    y, x = (height - side) // 2, (width - side) // 2
    frame[y:y + side, x:x + side] = face
    return frame


def pct(times_s):
    a = np.asarray(times_s) * 1000.0
    return "p50 %7.2f ms  p95 %7.2f ms  max %7.2f ms" % (np.percentile(a, 50), np.percentile(a, 95), a.max())


def timed(fn, frames, n):
    out = []
    for i in range(n):
        t = time.perf_counter()
        fn(frames[i % len(frames)])
        out.append(time.perf_counter() - t)
    return out


def noisy_frames(base, k):
    rng = np.random.RandomState(0)
    return [np.clip(base.astype(np.int16) + rng.randint(-3, 4, base.shape), 0, 255).astype(np.uint8)
            for _ in range(k)]


def backend_options(args):
    options = {"num_threads": args.threads}
    if args.pyfeat_random_weights:
        sys.path.insert(0, os.path.join(HERE, "..", "test", "pyfeat"))
        from random_weights import write_random_cache  # test helper: py-feat venv only
        cache = tempfile.mkdtemp(prefix="pyfeat-random-")
        atexit.register(shutil.rmtree, cache, True)     # ~660 MB of weights
        write_random_cache(cache)
        options.update(cache_dir=cache, offline=True)
        print("py-feat with RANDOM weights in %s: latency only, the scores mean nothing" % cache)
    return options


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--frames", type=int, default=200)
    ap.add_argument("--sizes", default="640x480", help="comma-separated WxH (default 640x480)")
    ap.add_argument("--threads", type=int, default=1, help="torch.set_num_threads (default 1)")
    ap.add_argument("--backend", default="minixception")
    ap.add_argument("--pyfeat-random-weights", action="store_true",
                    help="py-feat: build a random-weight cache first (timing only)")
    args = ap.parse_args()
    cv2.setNumThreads(1)
    sizes = [tuple(int(v) for v in s.lower().split("x")) for s in args.sizes.split(",") if s.strip()]

    t0 = time.perf_counter()
    import torch  # noqa: F401  (import cost reported separately from model load)
    imp = time.perf_counter() - t0
    options = backend_options(args)
    t0 = time.perf_counter()
    backend = make_backend(args.backend, **options)
    load = time.perf_counter() - t0
    print("backend %s (%s), torch threads %d, %d frames per size"
          % (backend.name, backend.version, args.threads, args.frames))
    print("import torch: %.3f s; backend construction (model load + detector): %.3f s" % (imp, load))

    for width, height in sizes:
        frames = noisy_frames(sample_frame(width, height), min(args.frames, 50))
        for f in frames[:5]:  # warm-up
            backend.score(f)
        results = []
        total = timed(lambda f: results.append(backend.score(f)), frames, args.frames)
        found = sum(r.face_found for r in results)
        print("\n%dx%d, face found in %d of %d" % (width, height, found, args.frames))
        print("  score() total         :", pct(total))
        if args.backend == "minixception":
            print("  gray + detect         :", pct(timed(lambda f: backend.detector.detect(face_detect.to_gray(f)),
                                                          frames, args.frames)))
            box = backend.detector.detect(face_detect.to_gray(frames[0]))
            if box is not None:
                crop = face_detect.square_crop(face_detect.to_gray(frames[0]), box, backend.margin, 64)
                print("  network (one crop)    :", pct(timed(lambda c: backend.predict_crops(c[None]),
                                                              [crop], args.frames)))
        box = results[0].face_box if results and results[0].face_found else None
        if box is not None:
            fixed = make_backend(args.backend, face_box=box, **options)
            print("  score(), fixed face box:", pct(timed(fixed.score, frames, args.frames)))


if __name__ == "__main__":
    main()
