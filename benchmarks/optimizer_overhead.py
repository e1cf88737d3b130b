#!/usr/bin/env python3
"""Optimizer overhead per trial: borfeo vs bayes_opt, at 10, 50 and 100 observations.

A plain script, not a test. Overhead = everything a trial costs besides the
robot and the camera: the proposal (ask / suggest), the model update (tell /
register), and the bookkeeping (the trial record, the frame saved as PNG, one
`RunLog.append` with fsync). The face is a cheap analytic stand-in (a smooth
bump over the 12 dimensions plus noise), so only the optimizers are timed.

borfeo runs through the real loop (`run_loop.OptimizationRun`, instant robot,
analytic scorer; its ask and tell timed by a thin wrapper, the PNG save from
the trial record's "log" timing, the append by a timed RunLog); the
published loop's `BayesianOptimization` (GP-UCB, 10 random points first) runs
in a plain suggest/register loop with the same record and the same RunLog.
Both in the same process, one thread, one after the other per repeat.

    .venv/bin/python benchmarks/optimizer_overhead.py [--repeats 3] [--window 5]
    .venv/bin/python benchmarks/optimizer_overhead.py --variants "borfeo:acq_optimizer=sampling"
"""

import argparse
import json
import os
import shutil
import sys
import tempfile
import time
import warnings

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import common  # noqa: E402

common.single_thread()

import numpy as np  # noqa: E402

EMOTIONS = ("anger", "disgust", "fear", "happiness", "sadness", "surprise", "neutral")
AT = (10, 50, 100)
PEAK = [40, 100, -150, 180, 200, 60, -200, 30, 0, 90, 50, 20]


class Bump:
    """P(sadness) peaks at PEAK (in command space); noisy like one camera frame."""

    def __init__(self, space, seed, noise=0.05, width=350.0):
        self.space = space
        self.peak = np.array(space.to_values(PEAK), dtype=float)
        self.rng = np.random.default_rng(seed)
        self.noise, self.width = noise, width

    def scores(self, values):
        d = np.linalg.norm(np.asarray(values, dtype=float) - self.peak)
        p = 0.9 * np.exp(-(d / self.width) ** 2) + self.rng.normal(0, self.noise)
        p = float(np.clip(p, 0.0, 1.0))
        s = np.full(len(EMOTIONS), (1.0 - p) / 6.0)
        s[EMOTIONS.index("sadness")] = p
        return s


def test_frame():
    """A realistic frame to save each trial (the simulated neutral face)."""
    try:
        from borfeo_ros.simface import FaceRenderer
        robot, _ = common.robot_and_space()
        return FaceRenderer(robot, noise=2.0).render(robot.neutral, seed=0)
    except Exception as e:  # noqa: BLE001 (a benchmark can do without the face)
        print("simulated face unavailable (%s); saving a synthetic frame" % e)
        y, x = np.mgrid[0:480, 0:640]
        return np.dstack([(x * 255 // 640), (y * 255 // 480), ((x + y) % 256)]).astype(np.uint8)


def timed_log_class():
    from borfeo_ros.run.trial_log import RunLog

    class TimedLog(RunLog):
        """RunLog whose append (json + write + fsync) is timed."""
        append_s = []

        def append(self, record):
            t0 = time.perf_counter()
            super().append(record)
            self.append_s.append(time.perf_counter() - t0)
    return TimedLog


def run_borfeo(space, robot, n_trials, seed, frame, root, kwargs):
    from borfeo_ros.run.loop import OptimizationRun, RunSettings
    from borfeo_ros.run.ports import Score
    from borfeo_ros.run.stand_in import InstantRobot
    from borfeo_ros.run.trial_log import read_trials

    bump = Bump(space, seed)
    rig = InstantRobot(robot.neutral)

    def score(not_before):
        return Score(bump.scores(rig.pose), True, frame, "analytic")

    TimedLog = timed_log_class()
    TimedLog.append_s = []
    log = TimedLog.open_new(root, "sadness", {"bench": "optimizer_overhead", "seed": seed})
    kw = dict(kwargs)
    kw.setdefault("seed", seed)
    opt = TimedOptimizer(common.make_borfeo(space, **kw))
    settings = RunSettings(emotion="sadness", n_trials=n_trials, settle=0.0, robot_retry_wait=0.0)
    OptimizationRun(settings, space, opt, rig, score, log, robot.neutral).run()
    # One row per trial: its ask, its tell (which happens after the trial's
    # record is written), its image save (the record's "log" timing), its append.
    trials = read_trials(log.run_dir)[0]
    return [{"n_obs": i, "propose": opt.ask_s[i], "update": opt.tell_s[i],
             "image": trials[i]["timings"]["log"], "append": TimedLog.append_s[i]}
            for i in range(min(len(opt.ask_s), len(opt.tell_s), len(trials)))]


class TimedOptimizer:
    """Times each ask and tell of the optimizer it wraps (the loop cannot tell)."""

    def __init__(self, opt):
        self._opt = opt
        self.ask_s, self.tell_s = [], []

    def __getattr__(self, name):
        return getattr(self._opt, name)

    def ask(self, *a, **kw):
        t0 = time.perf_counter()
        r = self._opt.ask(*a, **kw)
        self.ask_s.append(time.perf_counter() - t0)
        return r

    def tell(self, *a, **kw):
        t0 = time.perf_counter()
        self._opt.tell(*a, **kw)
        self.tell_s.append(time.perf_counter() - t0)

    def mark_failed(self, *a, **kw):
        self._opt.mark_failed(*a, **kw)
        self.tell_s.append(0.0)


def log_trial(log, index, params, values, s, frame):
    """The loop's bookkeeping for one trial: its record, its PNG, the append.
    Returns (record, seconds spent on the record and the PNG)."""
    from borfeo_ros.run.trial_log import utc_now
    t0 = time.perf_counter()
    record = {"index": index, "phase": "model", "emotion": "sadness", "params": params,
              "values": [int(v) for v in values], "scores": {e: float(v) for e, v in zip(EMOTIONS, s)},
              "objective": float(s[EMOTIONS.index("sadness")]), "face_found": True, "status": "ok",
              "stamp": utc_now()}
    record["image"] = log.save_image(index, frame)
    image = time.perf_counter() - t0
    log.append(record)
    return record, image


def run_bayesopt(space, robot, n_trials, seed, frame, root, kwargs):
    from bayes_opt import BayesianOptimization
    from bayes_opt.acquisition import UpperConfidenceBound

    bump = Bump(space, seed)
    names = ["p%02d" % i for i in range(space.n_dims)]
    pbounds = {n: (float(lo), float(hi)) for n, (lo, hi) in zip(names, space.bounds)}
    opt = BayesianOptimization(f=None, pbounds=pbounds, verbose=0, random_state=seed,
                               acquisition_function=UpperConfidenceBound(kappa=float(kwargs.get("kappa", 2.576))))
    TimedLog = timed_log_class()
    TimedLog.append_s = []
    log = TimedLog.open_new(root, "sadness", {"bench": "optimizer_overhead", "seed": seed})
    queue = opt.random_sample(int(kwargs.get("init_points", 10)))
    rows = []
    for index in range(n_trials):
        t0 = time.perf_counter()
        x = queue.pop(0) if queue else opt.suggest()
        params = [int(min(max(round(x[n]), lo), hi)) for n, (lo, hi) in zip(names, space.bounds)]
        values = space.to_values(params)
        propose = time.perf_counter() - t0
        record, image = log_trial(log, index, params, values, bump.scores(values), frame)
        t0 = time.perf_counter()
        opt.register(params=x, target=record["objective"])
        update = time.perf_counter() - t0
        rows.append({"n_obs": index, "propose": propose, "update": update, "image": image,
                     "append": TimedLog.append_s[-1]})
    return rows


def run_optuna_gp(space, robot, n_trials, seed, frame, root, kwargs):
    """Optuna's GPSampler (10 startup trials) in an ask/tell loop with the same
    record, image and RunLog as the others."""
    import optuna
    from optuna.distributions import IntDistribution
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    bump = Bump(space, seed)
    names = ["p%02d" % i for i in range(space.n_dims)]
    dist = {n: IntDistribution(int(lo), int(hi)) for n, (lo, hi) in zip(names, space.bounds)}
    study = optuna.create_study(direction="maximize", sampler=optuna.samplers.GPSampler(
        seed=seed, n_startup_trials=int(kwargs.get("n_startup_trials", 10))))
    TimedLog = timed_log_class()
    TimedLog.append_s = []
    log = TimedLog.open_new(root, "sadness", {"bench": "optimizer_overhead", "seed": seed})
    rows = []
    for index in range(n_trials):
        t0 = time.perf_counter()
        trial = study.ask(dist)          # the sampler's model work happens here
        params = space.repaired([trial.params[n] for n in names])
        values = space.to_values(params)
        propose = time.perf_counter() - t0
        record, image = log_trial(log, index, params, values, bump.scores(values), frame)
        t0 = time.perf_counter()
        study.tell(trial, record["objective"])
        update = time.perf_counter() - t0
        rows.append({"n_obs": index, "propose": propose, "update": update, "image": image,
                     "append": TimedLog.append_s[-1]})
    return rows


RUNNERS = {"borfeo": None, "bayesopt": run_bayesopt, "optuna_gp": run_optuna_gp}


def plot_growth(table, path):
    """Total seconds per trial (p50) against observations, one line per method."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(7, 4.2))
    for m, rows in table.items():
        ns = sorted(rows)
        ax.plot(ns, [rows[n]["total"][0] for n in ns], marker="o", label=m)
    ax.axhline(0.3, color="k", ls=":", lw=1, label="0.3 s")
    ax.axhline(0.5, color="k", ls="--", lw=1, label="0.5 s")
    ax.set_xlabel("observations")
    ax.set_ylabel("model + bookkeeping, s per trial (p50)")
    ax.set_yscale("log")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    ax.set_title("optimizer overhead per trial")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def gp_fit_share(space, n_obs, seed, kwargs):
    """borfeo's tell split: GP fit alone vs the whole tell (fit + acquisition), at n_obs."""
    from sklearn.base import clone
    bump = Bump(space, seed)
    kw = dict(kwargs)
    kw.setdefault("seed", seed)
    opt = common.make_borfeo(space, **kw)
    rng = np.random.default_rng(seed)
    pts = [space.repaired([int(rng.integers(lo, hi + 1)) for lo, hi in space.bounds]) for _ in range(n_obs)]
    ys = [float(bump.scores(space.to_values(p))[EMOTIONS.index("sadness")]) for p in pts]
    opt.tell_many(pts, ys)
    sk = opt.skopt_optimizer
    fits = []
    for _ in range(3):
        est = clone(sk.base_estimator_)
        t0 = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            est.fit(sk.space.transform(sk.Xi), sk.yi)
        fits.append(time.perf_counter() - t0)
    p, _ = opt.ask()
    t0 = time.perf_counter()
    opt.tell(p, 0.1)
    tell = time.perf_counter() - t0
    return float(np.median(fits)), tell


def summarise(rows_by_method, window):
    table = {}
    for m, rows in rows_by_method.items():
        table[m] = {}
        for n in AT:
            sel = [r for r in rows if n <= r["n_obs"] < n + window]
            if not sel:
                continue
            cols = {}
            for k in ("propose", "update", "image", "append"):
                a = [r[k] for r in sel]
                cols[k] = (common.pct(a, 50), common.pct(a, 95))
            tot = [r["propose"] + r["update"] + r["image"] + r["append"] for r in sel]
            cols["total"] = (common.pct(tot, 50), common.pct(tot, 95))
            cols["n"] = len(sel)
            table[m][n] = cols
    return table


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--repeats", type=int, default=3, help="independent runs per method (seeds)")
    p.add_argument("--window", type=int, default=5,
                   help="trials sampled per point: observations n .. n+window-1")
    p.add_argument("--variants", default="", help="extra borfeo configurations, ';' separated, "
                   "e.g. 'borfeo:acq_optimizer=sampling;borfeo:n_restarts_optimizer=5'")
    p.add_argument("--at", default="10,50,100", help="observation counts to report")
    p.add_argument("--no-bayesopt", action="store_true")
    p.add_argument("--optuna-gp", action="store_true", help="also Optuna's GPSampler (slow: ~1-2 s per trial)")
    p.add_argument("--repeats-others", type=int, default=None,
                   help="repeats for bayesopt / optuna_gp (default --repeats)")
    p.add_argument("--others-up-to", type=int, default=0,
                   help="run bayesopt / optuna_gp only up to this many observations (0: as borfeo)")
    p.add_argument("--plot", default=None, help="write the growth plot (PNG) here")
    p.add_argument("--breakdown", action="store_true", help="also time borfeo's GP fit alone")
    p.add_argument("--log-root", default=None, help="where the RunLogs go (default a temp dir, removed)")
    p.add_argument("--out", default=None, help="write the table as JSON here")
    args = p.parse_args(argv)
    global AT
    AT = tuple(int(n) for n in args.at.split(","))

    robot, space = common.robot_and_space()
    frame = test_frame()
    root = args.log_root or tempfile.mkdtemp(prefix="borfeo_overhead_")
    n_trials = max(AT) + args.window
    methods = [("borfeo", run_borfeo, {})]
    if not args.no_bayesopt:
        methods.append(("bayesopt", run_bayesopt, {}))
    if args.optuna_gp:
        methods.append(("optuna_gp", run_optuna_gp, {}))
    for v in filter(None, (s.strip() for s in args.variants.split(";"))):
        name, kw = common.parse_variant(v)
        methods.append((v, RUNNERS.get(name) or run_borfeo, kw))
    others = args.repeats if args.repeats_others is None else args.repeats_others
    rows = {m: [] for m, _, _ in methods}
    wall = {m: 0.0 for m, _, _ in methods}
    try:
        for rep in range(args.repeats):
            for m, fn, kw in methods:
                if fn is not run_borfeo and rep >= others:
                    continue
                t0 = time.perf_counter()
                n = n_trials
                if fn is not run_borfeo and args.others_up_to:
                    n = min(n_trials, args.others_up_to + args.window)
                rows[m] += fn(space, robot, n, rep, frame, root, kw)
                wall[m] += time.perf_counter() - t0
                print("repeat %d %-40s %.1f s" % (rep, m, time.perf_counter() - t0), flush=True)
    finally:
        if not args.log_root:
            shutil.rmtree(root, ignore_errors=True)
    table = summarise(rows, args.window)
    mach = common.machine()
    print("\n%s, %d cores, %s GiB; one thread; %d repeats x trials n..n+%d at each n; log on %s"
          % (mach["cpu"], mach["nproc"], mach["ram_gib"], args.repeats, args.window - 1,
             args.log_root or "a temp dir"))
    print("seconds per trial, p50 / p95 (propose = ask or suggest, update = tell or register)")
    print("%-40s %5s  %-15s %-15s %-15s %-15s %-15s" % ("method", "obs", "propose", "update", "image png",
                                                          "append+fsync", "TOTAL"))
    for m in table:
        for n, c in table[m].items():
            print("%-40s %5d  %s" % (m, n, " ".join("%-15s" % ("%.4f/%.4f" % c[k]) for k in
                                                      ("propose", "update", "image", "append", "total"))))
    verdict = []
    top = max(AT)
    if "borfeo" in table and top in table["borfeo"]:
        b = table["borfeo"][top]["total"][0]
        verdict.append(("borfeo p50 at %d observations <= 0.3 s" % top, b <= 0.3, "%.3f s" % b))
    for m in table:
        for n, limit in ((100, 0.3), (200, 0.5)):
            if m.startswith("borfeo") and n in table[m] and (m != "borfeo" or n != top):
                b = table[m][n]["total"][0]
                verdict.append(("%s p50 at %d observations <= %.1f s" % (m, n, limit), b <= limit, "%.3f s" % b))
        if "bayesopt" in table and top in table["bayesopt"]:
            o = table["bayesopt"][top]["total"][0]
            verdict.append(("borfeo p50 at %d observations < bayes_opt's" % top, b < o, "%.3f vs %.3f s" % (b, o)))
    for what, ok, val in verdict:
        print("%s  %s (%s)" % ("PASS" if ok else "MISS", what, val))
    fit = {}
    if args.breakdown:
        print("\nborfeo's tell split (one tell after n random observations; GP fit median of 3):")
        for n in AT:
            f, t = gp_fit_share(space, n, 0, {})
            fit[n] = {"gp_fit": f, "tell": t}
            print("  n=%3d  GP fit %.3f s, whole tell %.3f s -> acquisition optimization ~%.3f s"
                  % (n, f, t, max(0.0, t - f)))
    if args.plot:
        plot_growth(table, args.plot)
        print("wrote %s" % args.plot)
    if args.out:
        with open(args.out, "w") as f:
            json.dump({"machine": mach, "table": {m: {str(n): c for n, c in t.items()} for m, t in table.items()},
                       "verdict": [{"check": w, "pass": ok, "value": v} for w, ok, v in verdict],
                       "breakdown": fit, "repeats": args.repeats, "window": args.window,
                       "versions": common.versions("numpy", "skopt", "sklearn", "bayes_opt")}, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
