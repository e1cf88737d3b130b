#!/usr/bin/env python3
"""The default scorer's two runtimes side by side: OpenCV dnn (ONNX graph) vs PyTorch (a plain script).

For each runtime, in a fresh Python process on one thread (as the nodes run):
import time of the runtime, model load time (building the network from the
hdf5; for OpenCV also building the ONNX graph), the network alone on one
64x64 crop (p50/p95), the whole ``Backend.score`` on a 640x480 webcam-like
frame (Haar detection + crop + network), peak memory, and the size of the
runtime's installed packages. Then their disagreement on the reference crops.

    .venv/bin/python benchmarks/scorer_runtimes.py [--repeats 300]
"""

import argparse
import json
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)

CHILD = r"""
import json, os, resource, sys, time
for v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "OPENCV_FOR_THREADS_NUM"):
    os.environ[v] = "1"
sys.path.insert(0, os.path.join(sys.argv[1], "src"))
runtime, repeats = sys.argv[2], int(sys.argv[3])
import numpy as np, cv2
cv2.setNumThreads(1)
t0 = time.perf_counter()
if runtime == "torch":
    import torch
    torch.set_num_threads(1)
else:
    import onnx  # noqa: F401
import_s = time.perf_counter() - t0
from borfeo_ros.scoring import make_backend
from borfeo_ros.scoring.minixception_weights import preprocess
from borfeo_ros.scoring.samples import sample_photo
loads = []
for _ in range(5):
    b = make_backend("minixception", runtime=runtime, num_threads=1)
    loads.append(b.load_seconds)
rng = np.random.default_rng(0)
crop = preprocess(rng.integers(0, 256, (1, 64, 64)).astype(np.uint8))
for _ in range(20):
    b.model.predict(crop)
net = []
for _ in range(repeats):
    t = time.perf_counter(); b.model.predict(crop); net.append(time.perf_counter() - t)
face = cv2.imread(sample_photo("single_face.jpg"))
frame = np.full((480, 640, 3), 90, np.uint8)
side = 420
frame[30:30 + side, 110:110 + side] = cv2.resize(face, (side, side))
full = []
for i in range(max(20, repeats // 5)):
    noisy = np.clip(frame.astype(np.int16) + rng.integers(-3, 4, frame.shape), 0, 255).astype(np.uint8)
    t = time.perf_counter(); r = b.score(noisy); full.append(time.perf_counter() - t)
    assert r.face_found
z = np.load(os.path.join(sys.argv[1], "test", "fixtures", "scoring", "reference_inputs.npz"))
probs = b.model.predict(preprocess(z["crops"]))
ms = lambda xs, q: 1000.0 * float(np.percentile(xs, q))
print(json.dumps({"runtime": runtime, "import_s": import_s, "load_s_median": float(np.median(loads)),
                  "load_s_first": loads[0], "net_ms_p50": ms(net, 50), "net_ms_p95": ms(net, 95),
                  "score_ms_p50": ms(full, 50), "score_ms_p95": ms(full, 95),
                  "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
                  "probs": probs.tolist()}))
"""


def installed_mb(modules):
    """Disk size of the packages (and their bundled libraries) a runtime needs, in MB."""
    import importlib.util

    site = os.path.dirname(os.path.dirname(importlib.util.find_spec("numpy").origin))
    total = 0
    for name in os.listdir(site):
        if any(name == m or name.startswith((m + "-", m + ".")) for m in modules):
            path = os.path.join(site, name)
            for root, _, files in os.walk(path):
                total += sum(os.path.getsize(os.path.join(root, f)) for f in files
                             if not os.path.islink(os.path.join(root, f)))
    return total / 1e6


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=300)
    ap.add_argument("--rounds", type=int, default=3,
                    help="fresh processes per runtime, alternating; each figure is the lowest of the rounds "
                         "(the least disturbed by other work on a shared machine)")
    args = ap.parse_args()
    runs = {"opencv": [], "torch": []}
    for _ in range(args.rounds):
        for runtime in ("opencv", "torch"):
            out = subprocess.run([sys.executable, "-c", CHILD, ROOT, runtime, str(args.repeats)], check=True,
                                 stdout=subprocess.PIPE, universal_newlines=True).stdout
            runs[runtime].append(json.loads(out.strip().splitlines()[-1]))
    rows = []
    for runtime, results in runs.items():
        row = {k: min(r[k] for r in results) for k in results[0] if k not in ("runtime", "probs")}
        rows.append(dict(row, runtime=runtime, probs=results[0]["probs"]))
    sizes = {"opencv": installed_mb(["onnx", "ml_dtypes"]),
             "torch": installed_mb(["torch", "nvidia", "triton", "sympy", "networkx", "mpmath", "functorch"])}
    import cv2
    import numpy as np
    import torch

    print("mini-Xception runtimes, one thread, %d network runs, lowest of %d rounds (opencv %s, torch %s)"
          % (args.repeats, args.rounds, cv2.__version__, torch.__version__))
    fmt = "%-8s %9s %10s %10s %12s %12s %14s %14s %9s %11s"
    print(fmt % ("runtime", "import s", "load s", "1st load", "net p50 ms", "net p95 ms", "score p50 ms",
                 "score p95 ms", "RSS MB", "extra MB"))
    for r in rows:
        print(fmt % (r["runtime"], "%.3f" % r["import_s"], "%.3f" % r["load_s_median"], "%.3f" % r["load_s_first"],
                     "%.3f" % r["net_ms_p50"], "%.3f" % r["net_ms_p95"], "%.2f" % r["score_ms_p50"],
                     "%.2f" % r["score_ms_p95"], "%.0f" % r["peak_rss_mb"], "%.0f" % sizes[r["runtime"]]))
    diff = np.abs(np.array(rows[0]["probs"]) - np.array(rows[1]["probs"])).max()
    print("max |p_opencv - p_torch| on the 23 reference crops: %.2e" % diff)
    print("(extra MB: installed size of what the runtime adds to OpenCV/numpy: onnx + ml_dtypes, "
          "or torch and its dependencies)")


if __name__ == "__main__":
    main()
