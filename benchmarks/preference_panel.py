#!/usr/bin/env python3
"""Likert ratings or pairwise choices: which finds the face people judge best, at equal numbers of judgments.

A plain script, not a test (one thread). On the simulated face (the scorer on
rendered frames, the face box locked as on Nikola, no ROS), a simulated panel
whose latent judgment is known answers both kinds of question:

* **The latent judgment** of a face for an emotion is an impression ``u`` in
  0..1: the scorer's score of the emotion (mean of `LATENT_FRAMES` frames,
  the same frames for every loop) mixed with a landmark feature the scorer
  largely misses (benchmarks/human_model.py's `Panel`): fear 0.8 brows raised
  above the lids, happiness 0.5 lip corners raised, sadness 0.5 lip corners
  pulled below the lips' middle, surprise 0.5 mouth opening (`WEIGHTS`). The
  figures below are ``1 + 6 u``, the panel's noise-free judgment on the 1..7
  scale.
* **Each rater** (`N_RATERS` per session, taking turns) sees a face's
  impression with noise (sd `NOISE_SD` rating points) and maps it onto 1..7
  their own way: ``1 + 6 p ** gamma + bias + drift * t`` (``gamma`` =
  exp(N(0, `GAMMA_SD`)): one rater keeps to the low end, another to the high;
  ``bias`` N(0, `BIAS_SD`); ``drift`` N(0, `DRIFT_SD`) points over the session,
  ``t`` its share gone). A **Likert** answer is that, rounded to 1..7; a
  **pairwise** answer ("which looks more <emotion>?") compares the two faces'
  values on the same rater's map at the same moment: "about the same" when
  they are within `TIE_BAND` points, else the higher.

Two loops, each paying one judgment per trial, each the product's proposer driven directly (not
`OptimizationRun`, whose robot, photos and trial log cost time here and do not change what is
proposed):

* **Likert** (``objective:=human`` with ``min_raters:=1``): the product's
  ExpressionOptimizer (RunConfig's defaults, `common.make_borfeo`) told
  ``(rating - 1) / 6`` of one rater's rating of each trial; its pick is the
  trial of highest rating (the earliest of equals, the run's observed rule).
* **Preference** (``objective:=preference``): the product's
  PreferenceProposer (run/preference_optimizer.py, its defaults but
  `N_CANDIDATES` uniform and as many local candidates where the run has 300
  and 300, for the run time here), driven by ask / partner_for /
  tell_comparisons as the loop drives it: each new trial is compared with
  the earlier trial EUBO picks, and the model is refitted after every answer;
  the run's first trial has no partner, so its first judgment is its second
  trial's. Its pick is the incumbent (the compared trial of highest posterior
  mean utility, `PreferenceProposer.incumbent`'s rule).

Measured: the latent judgment of each loop's pick after 30, 60 and 100
judgments, the same seeds and raters for both loops (a seed draws the panel);
mean with a 95% t-interval, the paired difference with its interval, and a
sign count over seeds; and how many judgments the preference loop's mean
curve needs to reach the Likert loop's mean at 100. Each run is appended to
``<out>/runs.jsonl`` when it ends (``--resume`` skips those done).

    nice -n 10 .venv/bin/python benchmarks/preference_panel.py --out /tmp/bench/preference_panel
    .venv/bin/python benchmarks/preference_panel.py --quick
"""

import argparse
import json
import math
import os
import sys
import time
import zlib

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import common  # noqa: E402  (inserts <repo>/src into sys.path)

common.single_thread()

import numpy as np  # noqa: E402

import human_model  # noqa: E402  (the panel's landmark features)
from borfeo_ros.emotions import EMOTIONS  # noqa: E402

RUN_EMOTIONS = ("fear", "happiness", "sadness", "surprise")
WEIGHTS = {"fear": human_model.BROW_WEIGHT, "happiness": 0.5, "sadness": 0.5, "surprise": 0.5}
BUDGETS = (30, 60, 100)
N_RATERS = 6
NOISE_SD, BIAS_SD, GAMMA_SD, DRIFT_SD = 0.8, 0.5, 0.35, 0.6     # rating points (gamma: log sd)
TIE_BAND = 0.5
LATENT_FRAMES = 2
N_CANDIDATES = 100          # uniform, and as many about the incumbent
LOOPS = ("likert", "preference")


class LatentFace:
    """A pose's latent impression (0..1) of one emotion: the panel's judgment without noise, computed once."""

    def __init__(self, bb, panel, emotion):
        self.bb, self.panel, self.k = bb, panel, EMOTIONS.index(emotion)
        self.cache = {}

    def __call__(self, pose):
        key = tuple(int(v) for v in pose)
        if key not in self.cache:
            values = self.bb.space.to_values(list(key))
            seed = zlib.crc32(np.asarray(key, np.int64).tobytes()) % (1 << 30)   # the same frames in every loop
            scores = np.mean([self.bb.scores(values, seed=seed + i)[0] for i in range(LATENT_FRAMES)], axis=0)
            self.cache[key] = float(self.panel.impressions(values, scores)[self.k])
        return self.cache[key]


class Raters:
    """One session's raters: each a bias, a scale use (gamma), a drift over the session; they take turns."""

    def __init__(self, rng, n=N_RATERS, session=max(BUDGETS)):
        self.gamma = np.exp(rng.normal(0, GAMMA_SD, n))
        self.bias = rng.normal(0, BIAS_SD, n)
        self.drift = rng.normal(0, DRIFT_SD, n)
        self.n, self.session = n, float(session)

    def rater(self, t):
        """The rater of judgment ``t`` (from 0)."""
        return t % self.n

    def seen(self, u, t, rng):
        """Rater ``t``'s unrounded value (rating points) of a face of impression ``u`` at judgment ``t``."""
        r = self.rater(t)
        p = min(max(u + rng.normal(0, NOISE_SD / 6.0), 0.0), 1.0)
        return 1 + 6 * p ** self.gamma[r] + self.bias[r] + self.drift[r] * t / self.session

    def rate(self, u, t, rng):
        """A Likert answer, 1..7."""
        return int(min(max(round(self.seen(u, t, rng)), 1), 7))

    def compare(self, u_new, u_old, t, rng):
        """A pairwise answer about the new face: "trial" (it looks more so), "other" or "tie"."""
        d = self.seen(u_new, t, rng) - self.seen(u_old, t, rng)
        return "tie" if abs(d) < TIE_BAND else ("trial" if d > 0 else "other")


def likert_loop(bb, latent, raters, seed, n):
    """The latent impression of the Likert loop's pick after each of ``n`` judgments."""
    from borfeo_ros.run.ratings_collector import rating_to_unit
    rng = np.random.default_rng([seed, 1])
    opt = common.make_borfeo(bb.space, seed=seed)
    poses, ratings, picks = [], [], []
    for t in range(n):
        params, _ = opt.ask()
        pose = [int(p) for p in params]
        r = raters.rate(latent(pose), t, rng)
        opt.tell(params, rating_to_unit(r))
        poses.append(pose)
        ratings.append(r)
        picks.append(latent(poses[int(np.argmax(ratings))]))
    return picks


def preference_loop(bb, latent, raters, seed, n):
    """The latent impression of the preference loop's incumbent after each of ``n`` judgments."""
    from borfeo_ros.run.preference_optimizer import PreferenceProposer
    rng = np.random.default_rng([seed, 2])
    prop = PreferenceProposer(bb.space, EMOTIONS[latent.k], seed=seed, n_random=N_CANDIDATES, n_local=N_CANDIDATES)
    picks, index = [], 0
    while len(picks) < n:
        pose, _ = prop.ask()
        partner = prop.partner_for(pose)
        answers = []
        if partner is not None:
            t = len(picks)
            answers = [dict(trial=index, other=partner, rater="R%d" % raters.rater(t),
                            choice=raters.compare(latent(pose), latent(prop.poses[prop.trials.index(partner)]), t,
                                                  rng))]
        prop.tell_comparisons(index, pose, answers, np.zeros(len(EMOTIONS)))
        index += 1
        if answers:
            # incumbent()'s rule on the fit tell_comparisons just made to every answer (it would refit the same)
            best = max(prop.compared(), key=lambda k: (prop.value_of(k), -k))
            picks.append(latent(prop.poses[prop.trials.index(best)]))
    return picks


def interval(values):
    """(mean, 95% t-interval half-width) of ``values`` (NaN half-width for one value)."""
    v = np.asarray(values, float)
    if len(v) < 2:
        return float(v.mean()), float("nan")
    from scipy import stats
    return float(v.mean()), float(stats.t.ppf(0.975, len(v) - 1) * v.std(ddof=1) / math.sqrt(len(v)))


def judgments_to(curve, level):
    """The first judgment count (from 1) at which ``curve`` reaches ``level``, or None."""
    hit = np.flatnonzero(np.asarray(curve) >= level - 1e-12)
    return int(hit[0]) + 1 if len(hit) else None


def summarize(records, budgets):
    """(rows per emotion and budget, rows per emotion of judgments-to-Likert's-final) from the run records."""
    table, reach = [], []
    for e in [x for x in RUN_EMOTIONS if any(r["emotion"] == x for r in records)]:
        runs = {loop: {r["seed"]: 1 + 6 * np.asarray(r["picks"]) for r in records
                       if r["emotion"] == e and r["loop"] == loop} for loop in LOOPS}
        seeds = sorted(set(runs["likert"]) & set(runs["preference"]))
        if not seeds:
            continue
        for b in budgets:
            lik = [runs["likert"][s][b - 1] for s in seeds]
            pref = [runs["preference"][s][b - 1] for s in seeds]
            diff = np.subtract(pref, lik)
            table.append(dict(emotion=e, judgments=b, seeds=len(seeds), likert=interval(lik),
                              preference=interval(pref), difference=interval(diff),
                              better=int((diff > 1e-9).sum()), equal=int((np.abs(diff) <= 1e-9).sum()),
                              worse=int((diff < -1e-9).sum())))
        final = max(budgets)
        target = float(np.mean([runs["likert"][s][final - 1] for s in seeds]))
        mean_curve = np.mean([runs["preference"][s][:final] for s in seeds], axis=0)
        per_seed = [judgments_to(runs["preference"][s][:final], target) for s in seeds]
        reached = sorted(k for k in per_seed if k is not None)
        reach.append(dict(emotion=e, likert_final=target, mean_curve_reaches=judgments_to(mean_curve, target),
                          seeds_reaching=len(reached), seeds=len(seeds),
                          median_seed_reaches=float(np.median(reached)) if reached else None))
    return table, reach


def _cell(m_h):
    return "%.2f +- %.2f" % m_h if math.isfinite(m_h[1]) else "%.2f" % m_h[0]


def print_tables(table, reach, out=None):
    """The figures as markdown tables (on ``out``, default stdout)."""
    out = out or sys.stdout
    print("| emotion | judgments | seeds | Likert loop | preference loop | preference - Likert | "
          "better / equal / worse |", file=out)
    print("|---|---|---|---|---|---|---|", file=out)
    for r in table:
        print("| %s | %d | %d | %s | %s | %s | %d / %d / %d |"
              % (r["emotion"], r["judgments"], r["seeds"], _cell(r["likert"]), _cell(r["preference"]),
                 _cell(r["difference"]), r["better"], r["equal"], r["worse"]), file=out)
    print("", file=out)
    print("| emotion | Likert's final mean | preference mean curve reaches it at | seeds reaching it "
          "(median judgments) |", file=out)
    print("|---|---|---|---|", file=out)
    for r in reach:
        print("| %s | %.2f | %s | %d of %d (%s) |"
              % (r["emotion"], r["likert_final"], r["mean_curve_reaches"] or "not within the budget",
                 r["seeds_reaching"], r["seeds"],
                 "-" if r["median_seed_reaches"] is None else "%g" % r["median_seed_reaches"]), file=out)


def verdict(table, reach):
    """The issue's two targets, in words, from the figures."""
    lines = []
    for b in sorted({r["judgments"] for r in table}):
        rows = [r for r in table if r["judgments"] == b]
        higher = [r["emotion"] for r in rows if r["difference"][0] > 0]
        sure = [r["emotion"] for r in rows if math.isfinite(r["difference"][1])
                and r["difference"][0] - r["difference"][1] > 0]
        lines.append("at %d judgments the preference loop's mean is higher on %d of %d emotions (%s), its paired "
                     "95%% interval above 0 on %d (%s)" % (b, len(higher), len(rows), ", ".join(higher) or "none",
                                                          len(sure), ", ".join(sure) or "none"))
    final = max(r["judgments"] for r in table)
    half = [r["emotion"] for r in reach if r["mean_curve_reaches"] and r["mean_curve_reaches"] <= final // 2]
    lines.append("the preference mean curve reaches the Likert loop's %d-judgment mean within %d judgments on %d "
                 "of %d emotions (%s)" % (final, final // 2, len(half), len(reach), ", ".join(half) or "none"))
    return lines


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default="/tmp/bench/preference_panel")
    ap.add_argument("--emotions", default=",".join(RUN_EMOTIONS))
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--budgets", default=",".join(map(str, BUDGETS)), help="judgments at which picks are compared")
    ap.add_argument("--resume", action="store_true", help="keep the runs already in <out>/runs.jsonl")
    ap.add_argument("--quick", action="store_true", help="1 seed, fear, 20 judgments (budgets 10,20)")
    ap.add_argument("--report-only", action="store_true", help="print the figures of <out>/runs.jsonl, run nothing")
    args = ap.parse_args(argv)
    if args.quick:
        args.emotions, args.seeds, args.budgets = "fear", 1, "10,20"
    emotions = [e.strip() for e in args.emotions.split(",") if e.strip()]
    unknown = [e for e in emotions if e not in WEIGHTS]
    if unknown:
        ap.error("no panel feature for %s (there are: %s)" % (", ".join(unknown), ", ".join(WEIGHTS)))
    budgets = sorted(int(b) for b in args.budgets.split(","))
    n = max(budgets)
    os.makedirs(args.out, exist_ok=True)
    path = os.path.join(args.out, "runs.jsonl")
    records = []
    if (args.resume or args.report_only) and os.path.isfile(path):
        with open(path) as f:
            records = [r for r in map(json.loads, f) if len(r["picks"]) >= n]
    elif os.path.exists(path):
        os.remove(path)
    done = {(r["emotion"], r["loop"], r["seed"]) for r in records}
    t0 = time.time()
    if args.report_only:
        return report(records, budgets, args, t0)
    bb = common.BlackBox(lock_face_box=True)
    panel = human_model.Panel(bb, weights={e: WEIGHTS[e] for e in emotions})
    loops = {"likert": likert_loop, "preference": preference_loop}
    print("panel: %s; %d raters per session (noise %.1f, bias sd %.1f, scale-use gamma log-sd %.2f, drift sd %.1f "
          "points per session, ties within %.1f); %d seeds x %d judgments"
          % (", ".join("%s %.1f landmark" % (e, WEIGHTS[e]) for e in emotions), N_RATERS, NOISE_SD, BIAS_SD,
             GAMMA_SD, DRIFT_SD, TIE_BAND, args.seeds, n), flush=True)
    latents = {e: LatentFace(bb, panel, e) for e in emotions}
    # seed by seed, so that a run cut short has every emotion at fewer seeds (and --resume goes on)
    for seed in range(args.seeds):
        for e in emotions:
            latent = latents[e]
            for loop in LOOPS:
                if (e, loop, seed) in done:
                    continue
                raters = Raters(np.random.default_rng([seed, 0]), session=n)    # the same panel for both loops
                t1 = time.time()
                picks = loops[loop](bb, latent, raters, seed, n)
                rec = dict(emotion=e, loop=loop, seed=seed, picks=picks, seconds=time.time() - t1)
                records.append(rec)
                with open(path, "a") as f:
                    f.write(json.dumps(rec) + "\n")
                    f.flush()
                    os.fsync(f.fileno())
                print("%-9s seed %2d %-10s latent of the pick at %s: %s (%.0f s)"
                      % (e, seed, loop, "/".join(map(str, budgets)),
                         " ".join("%.2f" % (1 + 6 * picks[b - 1]) for b in budgets), rec["seconds"]), flush=True)
    return report(records, budgets, args, t0)


def report(records, budgets, args, t0):
    """Print the figures of ``records`` and write <out>/summary.json; returns 0."""
    table, reach = summarize(records, budgets)
    print("\nLatent judgment (1 + 6 u, the panel's noise-free 1..7) of each loop's pick, mean +- 95% interval:\n")
    print_tables(table, reach)
    print("")
    for line in verdict(table, reach):
        print("- " + line)
    info = dict(machine=common.machine(), seconds=time.time() - t0, args=vars(args), weights=WEIGHTS,
                raters=dict(n=N_RATERS, noise=NOISE_SD, bias_sd=BIAS_SD, gamma_log_sd=GAMMA_SD, drift_sd=DRIFT_SD,
                            tie_band=TIE_BAND), table=table, reach=reach)
    with open(os.path.join(args.out, "summary.json"), "w") as f:
        json.dump(info, f, indent=1, default=str)
    print("-> %s (%.0f s)" % (args.out, time.time() - t0))
    return 0


if __name__ == "__main__":
    sys.exit(main())
