#!/usr/bin/env python3
"""How far a babble run's best pose for a target is from the short runs' bar, and whether
moving one or two of its axes gets there (no ROS).

A plain script, not a test. It asks where a short run after a babble run
(self_model_warm_start.py) must look: near the babble's best, or in another basin.
Per seed, on the face of that script (Nikola or the twin, the face box locked):

1. the babble run as that script films it (the same seed and frames: the same trials);
2. the babble trial of the highest value for the target, re-filmed on the script's
   held-out frames;
3. its neighbours, each re-filmed the same way: every axis alone set to each of 9 values
   spread over its bounds, and --pairs poses with two axes drawn anew (uniformly, seeded),
   each repaired as the space repairs a proposal.

The bar is 95% of that seed's from-scratch best after 100 trials, re-scored, taken from a
self_model_warm_start.py <out>.jsonl (--reference). A seed whose best neighbour re-scores
below the bar cannot be closed by a short run's local steps around the babble's best.

    nice -n 5 .venv/bin/python benchmarks/babble_reach.py --reference /tmp/borfeo_bench/v3/nikola.jsonl
    nice -n 5 .venv/bin/python benchmarks/babble_reach.py --face twin --target surprise \\
        --reference /tmp/borfeo_bench/v3/twin.jsonl
"""

import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import common  # noqa: E402  (inserts <repo>/src into sys.path)

common.single_thread()

import numpy as np  # noqa: E402

import sample_efficiency as se  # noqa: E402  (load_jsonl)
import self_model_warm_start as sm  # noqa: E402

GRID = 9            # values per axis for the one-axis moves


def neighbours(best, bounds, n_pairs, rng):
    """(one-axis moves, two-axis moves) of `best`: every axis at GRID values over its bounds (the
    value it has left out), and n_pairs poses with two distinct axes drawn anew uniformly."""
    ones = []
    for i, (lo, hi) in enumerate(bounds):
        for v in np.linspace(lo, hi, GRID).round().astype(int):
            if int(v) != best[i]:
                p = list(best)
                p[i] = int(v)
                ones.append(p)
    pairs = []
    for _ in range(n_pairs):
        p = list(best)
        for i in rng.choice(len(bounds), size=2, replace=False):
            lo, hi = bounds[i]
            p[i] = int(rng.integers(lo, hi + 1))
        pairs.append(p)
    return ones, pairs


def reach(box, library, face, target_name, seed, threshold, cfg, n_pairs):
    """One seed: the babble's best for the target and the best of its neighbours, re-scored as the
    reference run `cfg` (its config: the babble's length, its space-filling trials and its
    optimizers' options, the held-out frames) re-scored."""
    face_i = sm.FACES.index(face)
    data = sm.babble(box, library, seed, cfg["babble"], face_i, cfg.get("babble_space_filling"),
                     options=cfg.get("babble_options"))
    [tgt] = sm.targets([target_name], None)
    rescorer = sm.Rescorer(box, tgt, face_i, sm.ALL_TARGETS.index(target_name), cfg["rescore"])
    ys = [tgt.value(s) for s in data["scores"]]
    best = [int(v) for v in data["xs"][int(np.argmax(ys))]]
    at_best = rescorer(best)
    space = box.space
    ones, pairs = neighbours(best, space.bounds, n_pairs, np.random.default_rng(seed))
    one_vals = [rescorer(space.repaired(p)) for p in ones]
    pair_vals = [rescorer(space.repaired(p)) for p in pairs]
    allv = np.array(one_vals + pair_vals)
    return {"seed": seed, "threshold": threshold, "babble_best": at_best,
            "best_one_axis": max(one_vals), "best_two_axes": max(pair_vals),
            "share_above_best": float(np.mean(allv > at_best)), "share_at_bar": float(np.mean(allv >= threshold))}


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--reference", required=True, metavar="JSONL",
                   help="a self_model_warm_start.py <out>.jsonl of this face (its from-scratch bars)")
    p.add_argument("--face", choices=("nikola", "twin"), default="nikola")
    p.add_argument("--target", choices=sm.EMOTION_TARGETS, default="happiness")
    p.add_argument("--pairs", type=int, default=300, help="two-axis moves per seed")
    p.add_argument("--work", default="/tmp/borfeo_bench/v3", help="where the twin's face files are (made if missing)")
    args = p.parse_args(argv)
    jobs = {j["seed"]: j for j in se.load_jsonl(args.reference)
            if j["face"] == args.face and args.target in j["targets"]}
    if not jobs:
        p.error("--reference has no %s run of %s" % (args.face, args.target))
    box = sm.black_box(args.face, args.work)
    library = common.expression_library(box.robot)
    rows = []
    print("%s, %s: seed, bar, babble's best, best one-axis move, best two-axis move, moves above the "
          "babble's best, moves at the bar (re-scored)" % (args.face, args.target), flush=True)
    for seed in sorted(jobs):
        j = jobs[seed]
        r = reach(box, library, args.face, args.target, seed, j["targets"][args.target]["threshold"], j["config"],
                  args.pairs)
        rows.append(r)
        print("  seed %d: %.3f  %.3f  %.3f  %.3f  %4.0f%%  %4.0f%%" % (
            seed, r["threshold"], r["babble_best"], r["best_one_axis"], r["best_two_axes"],
            100 * r["share_above_best"], 100 * r["share_at_bar"]), flush=True)
    closed = sum(max(r["best_one_axis"], r["best_two_axes"]) >= r["threshold"] for r in rows)
    at = sum(r["babble_best"] >= r["threshold"] for r in rows)
    print("%d of %d seeds: the babble's best at the bar; %d of %d: a move of one or two axes from it gets there"
          % (at, len(rows), closed, len(rows)))


if __name__ == "__main__":
    main()
