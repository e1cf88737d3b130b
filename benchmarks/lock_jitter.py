#!/usr/bin/env python3
"""How far the face box a run locks moves between runs, and what that does to the scores.

A plain script, not a test. A run locks the median box the detector finds on 5 neutral frames
(scoring/face_lock.py); this locks it `--locks` times on fresh frames of the simulated camera
and prints how far each lock is from their median (a share of the face's side: the detector's
jitter, which face_lock.KEEP_SHIFT must exceed), the boxes seen, and the seven scores of one
posed frame under the two most common boxes (scores of different crops are not comparable).

    .venv/bin/python benchmarks/lock_jitter.py --locks 30
"""

import argparse
import collections
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import common  # noqa: E402

common.single_thread()

import numpy as np  # noqa: E402


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--locks", type=int, default=30, help="locks of 5 neutral frames each")
    parser.add_argument("--poses", type=int, default=20, help="random poses scored in the two clusters' boxes")
    parser.add_argument("--pose-seed", type=int, default=0, help="the seed of the random poses")
    args = parser.parse_args(argv)
    from borfeo_ros.emotions import EMOTIONS
    from borfeo_ros.scoring import make_backend
    from borfeo_ros.scoring.face_lock import KEEP_SHIFT, lock_box

    box = common.BlackBox()
    frames = 5
    results = [box.backend.score(box.face.render(list(box.robot.neutral), seed=s)) for s in range(args.locks * frames)]
    locks = np.array([lock_box(results[k:k + frames]) for k in range(0, len(results), frames)], dtype=float)
    med = np.median(locks, axis=0)
    centres, c0 = locks[:, :2] + locks[:, 2:] / 2.0, med[:2] + med[2:] / 2.0
    dev = np.maximum(np.abs(centres - c0).max(axis=1), np.abs(locks[:, 2:] - med[2:]).max(axis=1)) / med[2]
    print("%d locks of %d neutral frames (camera %s)" % (len(locks), frames, box.camera))
    print("off their median box %s: median %.1f%%, 90th percentile %.1f%%, at most %.1f%% of the face's side "
          "(KEEP_SHIFT %.0f%%)" % (med.astype(int).tolist(), 100 * np.median(dev), 100 * np.percentile(dev, 90),
                                   100 * dev.max(), 100 * KEEP_SHIFT))
    seen = collections.Counter(tuple(int(v) for v in b) for b in locks).most_common()
    print("boxes: %s" % ", ".join("%s x%d" % (list(b), n) for b, n in seen))
    # the two most common boxes of the two clusters: the first box, and the first one 8 px or more from it
    first = seen[0][0]
    other = next(b for b, _ in seen if max(abs(u - v) for u, v in zip(b, first)) >= 8)
    backends = [make_backend("minixception", num_threads=1, face_box=list(b)) for b in (first, other)]
    rng = np.random.default_rng(args.pose_seed)
    diffs = []
    for k in range(args.poses):
        pose = box.space.to_values([int(rng.integers(lo, hi + 1)) for lo, hi in box.space.bounds])
        frame = box.face.render(pose, seed=1000 + k)
        a, b = (np.asarray(be.score(frame).scores) for be in backends)
        diffs.append(np.abs(a - b))
    diffs = np.array(diffs)
    print("%d random poses, one frame each, scored in %s and in %s:" % (args.poses, list(first), list(other)))
    print("  the largest of the seven scores' differences: median %.3f, 90th percentile %.3f, at most %.3f"
          % (np.median(diffs.max(axis=1)), np.percentile(diffs.max(axis=1), 90), diffs.max()))
    print("  per emotion, the median difference: %s" % ", ".join(
        "%s %.3f" % (e, v) for e, v in zip(EMOTIONS, np.median(diffs, axis=0))))


if __name__ == "__main__":
    main()
