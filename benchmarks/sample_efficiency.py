#!/usr/bin/env python3
"""Sample efficiency of borfeo's optimizer against baselines, on the simulated robot.

A plain script, not a test. Every method optimizes the same black box: the
12-dimension symmetric/signed space of config/nikola.yaml -> safe 35 values
(`ParameterSpace.to_values`) -> the simulated face (one 640x480 frame, camera
noise from a per-evaluation seed) -> the mini-Xception scorer -> the target
emotion's probability. Each method pays for each of its own evaluations.

Methods (--methods, comma separated):
  borfeo        the optimizer as optimize.launch sets it up (RunConfig's
                defaults: GP-UCB kappa 1.96 with its exploiting steps and Thompson
                draws, 7 LHS initial points, the GP settings, the logit warp of the
                objective, the confirm phase), no seed expression.
  borfeo_proto  the same, and trial 1 is the emotion's prototype: what
                optimize.launch runs (~seed_with_prototype, default on).
  random        uniform integers in the same box.
  bayesopt      the published loop: bayes_opt.BayesianOptimization, GP-UCB
                (its default kappa 2.576), 10 random + 90 suggested points over
                the 12 dimensions as continuous bounds; each proposal is rounded
                to the nearest integer per dimension and mapped with
                space.to_values; the GP is told the continuous point it proposed.
  optuna_tpe    Optuna's TPESampler (10 startup trials), integer distributions.
  optuna_gp     Optuna's GPSampler (10 startup trials), integer distributions.
  borfeo:k=v,.. the same with other ExpressionOptimizer options (optimizer_settings.py),
                e.g. borfeo:kappa=1.0 or borfeo:n_initial=20,initial_point_generator=sobol;
                also gp_restarts=N (restarts of skopt's GP hyperparameter fit),
                gp_prior=none (skopt's GP throughout), objective_warp=none (the GP of
                the raw score, not its logit); the
                variants measured and not kept (proposers/): acq_func=LogEI (borfeo's
                own search), acq_search=local (GP-UCB by that search), hidden_face=model
                (a visibility model for poses that hid the face);
                and two that are not optimizer arguments: confirm_top=K (a run
                with budget c spends its last K trials re-filming the K best
                candidates by posterior mean; re-scored @c is the one kept) and
                prior_trials=N (warm start from an earlier run of N trials on
                the face before --worn-face wore it).

Reported: best-so-far of the observed objective (median and quartiles over
seeds), and, because one noisy frame flatters whatever got lucky, the best
trial's *re-scored* value: its mean over --rescore held-out frames (same
frame seeds for every method; measurement only, not counted as trials).

    .venv/bin/python benchmarks/sample_efficiency.py --quick
    .venv/bin/python benchmarks/sample_efficiency.py --workers 2 --out /tmp/bench/sample_eff
    .venv/bin/python benchmarks/sample_efficiency.py --report-only /tmp/bench/sample_eff.jsonl
"""

import argparse
import json
import os
import sys
import time
import warnings

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import common  # noqa: E402  (inserts <repo>/src into sys.path)

common.single_thread()

import numpy as np  # noqa: E402

EMOTIONS = ("anger", "disgust", "fear", "happiness", "sadness", "surprise", "neutral")
DEFAULT_METHODS = ("borfeo", "borfeo_proto", "random", "bayesopt")
KNOWN = ("borfeo", "borfeo_proto", "random", "bayesopt", "optuna_tpe", "optuna_gp")
CHECKPOINTS = (30, 50, 100)
COLORS = {"borfeo": "tab:blue", "borfeo_proto": "tab:cyan", "random": "tab:gray",
          "bayesopt": "tab:red", "optuna_tpe": "tab:green", "optuna_gp": "tab:olive"}


# ---- the black box, one per worker process ------------------------------------
_BB = None
_LIB = None
_PRISTINE = None   # with --worn-face: the face before it wore (where prior runs were filmed)


def _init_worker(camera, lock_face_box=False, wear=0.0):
    global _BB, _LIB, _PRISTINE
    common.single_thread()
    _BB = common.BlackBox(camera, lock_face_box=lock_face_box)
    _LIB = common.expression_library(_BB.robot)
    _PRISTINE = _BB
    if wear:
        _BB = common.BlackBox(camera, lock_face_box=lock_face_box)
        _BB.wear_out(wear, seed=16)


def frame_seed(emotion, rep, trial):
    """The camera-noise seed of one evaluation: differs per trial, emotion and seed."""
    return 10_000_000 + EMOTIONS.index(emotion) * 100_000 + rep * 1000 + trial


def prior_seed(emotion, rep, trial):
    """Frame seeds of the earlier run a warm start reads (borfeo:prior_trials=N)."""
    return 30_000_000 + EMOTIONS.index(emotion) * 100_000 + rep * 1000 + trial


def prior_run(emotion, rep, n):
    """An earlier day's run: default borfeo, n trials on the face before it wore
    (its own optimizer seed and frames). Returns (xs, ys, hidden)."""
    space = _PRISTINE.space
    opt = common.make_borfeo(space, seed=5000 + rep)
    xs, ys, hidden = [], [], []
    for t in range(n):
        params, _ = opt.ask()
        y, _ = _PRISTINE.objective(space.to_values(params), emotion, prior_seed(emotion, rep, t))
        if y is None:
            opt.mark_face_hidden(params)
            hidden.append(params)
        else:
            opt.tell(params, y)
            xs.append(params)
            ys.append(y)
    return xs, ys, hidden


def confirm_seed(emotion, rep, checkpoint, j):
    """The frame seed of the j-th confirmation trial of a run with budget `checkpoint`."""
    return 20_000_000 + EMOTIONS.index(emotion) * 100_000 + rep * 1000 + checkpoint * 5 + j


def heldout_seeds(emotion, k):
    """The k frame seeds a best trial is re-scored on (the same for every method)."""
    return [900_000_000 + EMOTIONS.index(emotion) * 1000 + j for j in range(k)]


def parse_method(spec):
    """'borfeo:kappa=1.0,n_initial=20' -> ('borfeo', {'kappa': 1.0, 'n_initial': 20})."""
    name, kwargs = common.parse_variant(spec)
    if name not in KNOWN:
        raise ValueError("unknown method %r; known: %s" % (name, ", ".join(KNOWN)))
    return name, kwargs


# ---- methods: each yields its trials through `evaluate` ------------------------
class Trace:
    """One run of one method: its trials (params, objective, phase), their model and evaluation times, and
    what a confirm phase chose."""

    def __init__(self, emotion, rep):
        self.emotion, self.rep = emotion, rep
        self.params, self.objectives, self.phases = [], [], []
        self.model_s, self.eval_s = [], []
        self.chosen = {}      # checkpoint -> params chosen by confirmation (borfeo:confirm_top=k)
        self.confirm = {}     # checkpoint -> what the confirmation filmed
        self._t_model = time.perf_counter()

    def evaluate(self, params, phase):
        """Score one integer vector (a trial); returns the objective or None (no face)."""
        t0 = time.perf_counter()
        self.model_s.append(t0 - self._t_model)
        values = _BB.space.to_values([int(p) for p in params])
        y, _ = _BB.objective(values, self.emotion, frame_seed(self.emotion, self.rep, len(self.params)))
        self.params.append([int(p) for p in params])
        self.objectives.append(y)
        self.phases.append(phase)
        t1 = time.perf_counter()
        self.eval_s.append(t1 - t0)
        self._t_model = t1
        return y


def run_borfeo(trace, n_trials, kwargs, prototype=False):
    """borfeo (common.make_borfeo with the method's options), driven by ask/tell as run.loop does; prototype:
    the emotion's prototype as trial 1."""
    space = _BB.space
    seeds = []
    if prototype:
        seeds = [space.from_values(_LIB.get("prototype_" + trace.emotion))]   # as run_loop does
    # The confirm phase as optimize.launch runs it (the optimizer's own
    # settings come the same way, in make_borfeo), the variant's on top.
    from borfeo_ros.run.config import RunConfig
    kw = dict(confirm_top=RunConfig().confirm_top)
    kw.update(kwargs)
    kw.setdefault("seed", trace.rep)
    confirm_top = int(kw.pop("confirm_top", 0))
    n_prior = int(kw.pop("prior_trials", 0))
    opt = common.make_borfeo(space, n_seeds=len(seeds), **kw)
    if n_prior:
        # What ~prior does: an earlier run's trials told first (not counted here).
        opt.warm_start(*prior_run(trace.emotion, trace.rep, n_prior))
    # A run with budget c and confirm_top k spends its last k trials re-filming
    # the k best candidates by posterior mean: here, after c - k trials of the
    # long run, those k are filmed on frames of their own (the long run goes on
    # untouched) and the one with the best re-filmed value is that budget's choice.
    confirm_at = {c - confirm_top: c for c in CHECKPOINTS if confirm_top and c <= n_trials}
    for t in range(n_trials + 1):
        if t in confirm_at:
            _confirm(trace, opt, confirm_at[t], confirm_top)
        if t == n_trials:
            break
        if seeds:
            params, phase = seeds.pop(0), "seed"
        else:
            params, phase = opt.ask()
        y = trace.evaluate(params, phase)
        if y is None:
            # run_loop looks again at neutral; the benchmark's camera always
            # finds the neutral face, so the pose hid it.
            opt.mark_face_hidden(params)
        else:
            opt.tell(params, y)


def _confirm(trace, opt, checkpoint, k):
    from borfeo_ros.run.confirm import choose_confirmed, confirm_candidates
    records = [{"params": p, "objective": y, "status": "ok" if y is not None else "failed"}
               for p, y in zip(trace.params, trace.objectives)]
    cands = confirm_candidates(records, k, opt.posterior_mean)
    filmed = []
    for j, p in enumerate(cands):
        values = _BB.space.to_values(p)
        y, _ = _BB.objective(values, trace.emotion, confirm_seed(trace.emotion, trace.rep, checkpoint, j))
        filmed.append({"params": p, "objective": y, "status": "ok" if y is not None else "failed"})
    best = choose_confirmed(filmed)
    if best is not None:
        trace.chosen[checkpoint] = best[0]
    trace.confirm[str(checkpoint)] = {"candidates": cands, "values": [f["objective"] for f in filmed]}


def run_random(trace, n_trials, kwargs):
    """Uniform integers in the box."""
    rng = np.random.default_rng(7919 + trace.rep)
    for _ in range(n_trials):
        trace.evaluate([int(rng.integers(lo, hi + 1)) for lo, hi in _BB.space.bounds], "random")


def bayesopt_names(space):
    """The parameter names the peers' optimizers see (p00, p01, ...)."""
    return ["p%02d" % i for i in range(space.n_dims)]


def bayesopt_to_params(space, x):
    """A bayes_opt proposal (dict of floats) -> the integer vector commanded."""
    return [int(min(max(int(round(float(x[n]))), lo), hi))
            for n, (lo, hi) in zip(bayesopt_names(space), space.bounds)]


def run_bayesopt(trace, n_trials, kwargs):
    """BayesianOptimization.maximize(init_points=10, n_iter=n_trials-10), spelled
    out as its own random_sample / suggest / register so each trial is timed."""
    from bayes_opt import BayesianOptimization
    from bayes_opt.acquisition import UpperConfidenceBound
    space = _BB.space
    pbounds = {n: (float(lo), float(hi)) for n, (lo, hi) in zip(bayesopt_names(space), space.bounds)}
    acq = UpperConfidenceBound(kappa=float(kwargs.get("kappa", 2.576)))   # bayes_opt's default
    opt = BayesianOptimization(f=None, pbounds=pbounds, acquisition_function=acq,
                               random_state=trace.rep, verbose=0)
    init_points = int(kwargs.get("init_points", 10))
    queue = opt.random_sample(init_points)
    for _t in range(n_trials):
        if queue:
            x, phase = queue.pop(0), "initial"
        else:
            x, phase = opt.suggest(), "model"
        y = trace.evaluate(bayesopt_to_params(space, x), phase)
        opt.register(params=x, target=0.0 if y is None else y)


def run_optuna(trace, n_trials, kwargs, sampler="tpe"):
    """Optuna's TPE or GP sampler (10 startup trials) over integer distributions, ask/tell."""
    import optuna
    from optuna.distributions import IntDistribution
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    if sampler == "tpe":
        s = optuna.samplers.TPESampler(seed=trace.rep, n_startup_trials=int(kwargs.get("n_startup_trials", 10)))
    else:
        s = optuna.samplers.GPSampler(seed=trace.rep, n_startup_trials=int(kwargs.get("n_startup_trials", 10)))
    study = optuna.create_study(direction="maximize", sampler=s)
    names = bayesopt_names(_BB.space)
    dist = {n: IntDistribution(int(lo), int(hi)) for n, (lo, hi) in zip(names, _BB.space.bounds)}
    for t in range(n_trials):
        trial = study.ask(dist)
        y = trace.evaluate([trial.params[n] for n in names], "initial" if t < 10 else "model")
        study.tell(trial, 0.0 if y is None else y)


def rescore(trace, k, cache):
    """Mean objective of a point over k held-out frames (not a trial)."""
    out = {}
    for c in sorted(set(CHECKPOINTS) | {len(trace.objectives)}):
        if c > len(trace.objectives):
            continue
        ys = [(y if y is not None else -1.0) for y in trace.objectives[:c]]
        i = int(np.argmax(ys))
        argmax_key = tuple(trace.params[i])
        key = argmax_key
        if c in trace.chosen:          # confirmation chose this budget's best
            key = tuple(trace.chosen[c])
            i = next((n for n, p in enumerate(trace.params) if tuple(p) == key), -1)
        for kk in {key, argmax_key}:
            if kk not in cache:
                values = _BB.space.to_values(list(kk))
                vals = [_BB.objective(values, trace.emotion, s)[0] for s in heldout_seeds(trace.emotion, k)]
                cache[kk] = [0.0 if v is None else float(v) for v in vals]
        out[str(c)] = {"trial": i, "observed": trace.objectives[i] if i >= 0 else None,
                       "mean": float(np.mean(cache[key])), "frames": cache[key],
                       "confirmed": c in trace.chosen,
                       # the best observed trial's re-scored mean (the rule without confirmation)
                       "argmax_mean": float(np.mean(cache[argmax_key]))}
    return out


def run_job(job):
    """One (emotion, method, seed, trials, rescore frames) run: its per-run record."""
    emotion, spec, rep, n_trials, k_rescore = job
    name, kwargs = parse_method(spec)
    trace = Trace(emotion, rep)
    t0 = time.perf_counter()
    if name in ("borfeo", "borfeo_proto"):
        run_borfeo(trace, n_trials, kwargs, prototype=(name == "borfeo_proto"))
    elif name == "random":
        run_random(trace, n_trials, kwargs)
    elif name == "bayesopt":
        run_bayesopt(trace, n_trials, kwargs)
    elif name == "optuna_tpe":
        run_optuna(trace, n_trials, kwargs, "tpe")
    elif name == "optuna_gp":
        run_optuna(trace, n_trials, kwargs, "gp")
    wall = time.perf_counter() - t0
    res = rescore(trace, k_rescore, {}) if k_rescore > 0 else {}
    return {"emotion": emotion, "method": spec, "seed": rep, "n_trials": n_trials,
            "objectives": trace.objectives, "params": trace.params, "phases": trace.phases,
            "model_s": trace.model_s, "eval_s": trace.eval_s, "wall_s": wall, "rescored": res,
            "confirm": trace.confirm, "face_lock": _BB.face_box is not None, "wear": _BB.wear,
            "no_face": sum(y is None for y in trace.objectives)}


# ---- analysis -------------------------------------------------------------------
def best_so_far(objectives):
    """The running maximum of the objectives (a lost face counts as nothing)."""
    a = np.array([np.nan if y is None else y for y in objectives], dtype=float)
    return np.fmax.accumulate(a)


def runs_of(results, emotion, method):
    """The runs of one method on one emotion."""
    return [r for r in results if r["emotion"] == emotion and r["method"] == method]


def curves(runs):
    """The runs' best-so-far curves, cut to the shortest, one row each."""
    n = min(r["n_trials"] for r in runs)
    return np.array([best_so_far(r["objectives"])[:n] for r in runs])


def trials_to(curve, threshold):
    """The trial (from 1) at which a best-so-far curve first reaches threshold, None if it never does."""
    hit = np.flatnonzero(np.asarray(curve) >= threshold)
    return int(hit[0] + 1) if hit.size else None


def trials_to_interval(C, threshold, n_boot=2000, seed=0):
    """5th and 95th percentiles of the median curve's trials to threshold over
    bootstrap resamples of the runs (rows of C): how much that single figure
    moves with the seeds, as the IQRs show for the values. A resample whose
    median curve never gets there counts as one trial past the budget, and a
    percentile that lands there is None (not reached)."""
    C = np.asarray(C, dtype=float)
    rng = np.random.default_rng(seed)
    n_runs, n = C.shape
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)   # columns of failed first trials: all NaN
        t = [trials_to(np.nanmedian(C[rng.integers(0, n_runs, n_runs)], axis=0), threshold) or n + 1
             for _ in range(n_boot)]
    return tuple(None if v > n else int(v) for v in np.percentile(t, [5, 95], method="nearest"))


def q3(a):
    """(median, 25th, 75th percentile), NaNs left out."""
    a = np.asarray(a, dtype=float)
    a = a[~np.isnan(a)]
    if a.size == 0:
        return (float("nan"),) * 3
    return tuple(float(np.percentile(a, q)) for q in (50, 25, 75))


def fmt(m):
    """A (median, q25, q75) triple as 'median [q25-q75]'."""
    return "%.3f [%.3f-%.3f]" % m


def analyse(results):
    """Per-emotion tables, targets and the data of the plots."""
    emotions = [e for e in EMOTIONS if any(r["emotion"] == e for r in results)]
    methods = sorted(dict.fromkeys(r["method"] for r in results),
                     key=lambda m: (KNOWN.index(m.split(":")[0]), m))
    report = {"emotions": {}, "methods": methods}
    for e in emotions:
        er = {"methods": {}}
        curves_of = {}    # method -> its runs' best-so-far curves
        present = [m for m in methods if runs_of(results, e, m)]
        n_trials = min(r["n_trials"] for r in results if r["emotion"] == e)
        cps = [c for c in CHECKPOINTS if c <= n_trials] or [n_trials]
        if n_trials not in cps:
            cps.append(n_trials)
        for m in present:
            runs = runs_of(results, e, m)
            C = curves_of[m] = curves(runs)
            md = {"n_runs": len(runs), "observed": {}, "rescored": {},
                  "median_curve": np.nanmedian(C, axis=0).tolist(),
                  "q25_curve": np.nanpercentile(C, 25, axis=0).tolist(),
                  "q75_curve": np.nanpercentile(C, 75, axis=0).tolist(),
                  "model_s_p50": float(np.median([s for r in runs for s in r["model_s"][10:]] or [0])),
                  "eval_s_p50": float(np.median([s for r in runs for s in r["eval_s"]])),
                  "wall_s_median": float(np.median([r["wall_s"] for r in runs])),
                  "no_face": int(sum(r["no_face"] for r in runs))}
            for c in cps:
                md["observed"][str(c)] = q3(C[:, c - 1])
                vals = [r["rescored"][str(c)]["mean"] for r in runs if str(c) in r.get("rescored", {})]
                md["rescored"][str(c)] = q3(vals) if vals else None
            er["methods"][m] = md
        # 95% of the best value any method found: of the best median final best-so-far.
        ref = max(er["methods"][m]["median_curve"][-1] for m in present)
        thr = 0.95 * ref
        er["reference"], er["threshold"], er["checkpoints"], er["n_trials"] = ref, thr, cps, n_trials
        for m in present:
            md = er["methods"][m]
            md["median_curve_reaches"] = trials_to(md["median_curve"], thr)
            C = curves_of[m]
            md["median_curve_reaches_90"] = trials_to_interval(C, thr)
            per_run = [trials_to(c, thr) for c in C]
            md["runs_reaching"] = sum(p is not None for p in per_run)
            srt = sorted(p if p is not None else np.inf for p in per_run)
            med = float(np.median(srt))
            md["median_trials_to_95"] = None if not np.isfinite(med) else med
        er["targets"] = targets(er)
        report["emotions"][e] = er
    return report


def targets(er):
    """PASS/MISS: borfeo@30 >= random@100 and borfeo@100 >= bayesopt@100 (medians)."""
    ms, out = er["methods"], []
    last = str(max(er["checkpoints"]))
    early = "30" if "30" in ms.get("borfeo", {}).get("observed", {}) else last
    for b in [m for m in ms if m.split(":")[0] in ("borfeo", "borfeo_proto")]:
        for kind in ("observed", "rescored"):
            if "random" in ms and ms[b][kind].get(early) and ms["random"][kind].get(last):
                mine, theirs = ms[b][kind][early][0], ms["random"][kind][last][0]
                out.append({"method": b, "kind": kind, "check": "%s@%s >= random@%s" % (b, early, last),
                            "mine": mine, "theirs": theirs, "pass": bool(mine >= theirs)})
            if "bayesopt" in ms and ms[b][kind].get(last) and ms["bayesopt"][kind].get(last):
                mine, theirs = ms[b][kind][last][0], ms["bayesopt"][kind][last][0]
                out.append({"method": b, "kind": kind, "check": "%s@%s >= bayesopt@%s" % (b, last, last),
                            "mine": mine, "theirs": theirs, "pass": bool(mine >= theirs)})
    return out


def print_report(report, out=sys.stdout):
    """The per-emotion tables of analyse()'s report, as text."""
    w = out.write
    for e, er in report["emotions"].items():
        cps = er["checkpoints"]
        w("\n== %s (%d trials; median [IQR] over seeds) ==\n" % (e, er["n_trials"]))
        for kind, title in (("observed", "best observed objective (one frame)"),
                            ("rescored", "best trial re-scored (mean of held-out frames)")):
            w("%s\n" % title)
            w("  %-26s %s\n" % ("method", "".join("%-24s" % ("@%d" % c) for c in cps)))
            for m, md in er["methods"].items():
                cells = [fmt(md[kind][str(c)]) if md[kind].get(str(c)) else "-" for c in cps]
                w("  %-26s %s\n" % ("%s (n=%d)" % (m, md["n_runs"]), "".join("%-24s" % c for c in cells)))
        w("trials to reach 95%% of the best median final value (%.3f -> %.3f):\n"
          % (er["reference"], er["threshold"]))
        for m, md in er["methods"].items():
            w("  %-26s median curve: %-6s %-12s per run: median %-6s (%d/%d runs reach)   "
              "model p50 %.3f s/trial, eval p50 %.3f s, run %.0f s%s\n"
              % (m, md["median_curve_reaches"] or ">%d" % er["n_trials"], reaches_90(md, er["n_trials"]),
                 "%.0f" % md["median_trials_to_95"] if md["median_trials_to_95"] else ">%d" % er["n_trials"],
                 md["runs_reaching"], md["n_runs"], md["model_s_p50"], md["eval_s_p50"], md["wall_s_median"],
                 ", %d no-face frames" % md["no_face"] if md["no_face"] else ""))
        for t in er["targets"]:
            w("  %s  %-9s %-40s %.3f vs %.3f\n" % ("PASS" if t["pass"] else "MISS", t["kind"], t["check"],
                                                 t["mine"], t["theirs"]))


def reaches_90(md, n_trials):
    """The bootstrap interval of the median curve's trials to 95%, as printed: [lo-hi]."""
    lo, hi = md.get("median_curve_reaches_90") or (None, None)
    return "[%s-%s]" % tuple(">%d" % n_trials if v is None else "%d" % v for v in (lo, hi))


def markdown(report):
    """The tables of docs/benchmarks.md: median [IQR] over seeds."""
    L = []
    for e, er in report["emotions"].items():
        cps = er["checkpoints"]
        L.append("#### %s\n" % e)
        L.append("| method | runs | " + " | ".join("best @%d" % c for c in cps) + " | "
                 + " | ".join("re-scored @%d" % c for c in cps)
                 + " | trials to %.3f [bootstrap 5-95%%] | runs reaching |" % er["threshold"])
        L.append("|" + " --- |" * (2 + 2 * len(cps) + 2))
        for m, md in er["methods"].items():
            obs = [fmt(md["observed"][str(c)]) for c in cps]
            res = [fmt(md["rescored"][str(c)]) if md["rescored"].get(str(c)) else "-" for c in cps]
            L.append("| %s | %d | %s | %s | %s %s | %d/%d |" % (
                m, md["n_runs"], " | ".join(obs), " | ".join(res),
                md["median_curve_reaches"] or ">%d" % er["n_trials"], reaches_90(md, er["n_trials"]),
                md["runs_reaching"], md["n_runs"]))
        L.append("")
        for t in er["targets"]:
            L.append("- **%s** (%s) %s: %.3f vs %.3f" % ("PASS" if t["pass"] else "MISS", t["kind"], t["check"],
                                                     t["mine"], t["theirs"]))
        L.append("")
    return "\n".join(L) + "\n"


def read_peers(md_path):
    """Published per-emotion tables (docs/benchmarks.md, as `markdown` writes
    them) -> {emotion: {method: {"observed": {c: (med, q25, q75)}, "rescored": ...}}}.
    The other methods' runs are deterministic (seeded optimizers and frames)
    and do not use borfeo's code, so their published figures can stand in for
    a re-run."""
    import re
    cell = re.compile(r"([0-9.]+) \[([0-9.]+)-([0-9.]+)\]")
    out, emotion, cps = {}, None, []
    with open(md_path) as f:
        for line in f:
            m = re.match(r"#{3,4} (\w+)\s*$", line)
            if m:
                emotion = m.group(1) if m.group(1) in EMOTIONS else None
                continue
            if emotion and line.startswith("| method | runs |"):
                cps = [int(c) for c in re.findall(r"best @(\d+)", line)]
                continue
            if emotion and cps and line.startswith("| ") and not line.startswith("| ---"):
                parts = [x.strip() for x in line.strip().strip("|").split("|")]
                vals = [cell.match(x) for x in parts[2:2 + 2 * len(cps)]]
                if len(vals) < 2 * len(cps) or not all(vals):
                    continue
                t = lambda m: tuple(float(g) for g in m.groups())  # noqa: E731
                out.setdefault(emotion, {})[parts[0]] = {
                    "observed": {str(c): t(v) for c, v in zip(cps, vals[:len(cps)])},
                    "rescored": {str(c): t(v) for c, v in zip(cps, vals[len(cps):])},
                    "trials_to": parts[2 + 2 * len(cps)]}
    return out


def peer_targets(report, peers, mine_prefix=("borfeo", "borfeo_proto")):
    """Each borfeo method of this run against every published peer, re-scored
    @30 and @100: PASS (median >=), and whether the IQRs overlap (within noise)."""
    rows = []
    for e, er in report["emotions"].items():
        theirs = {m: v for m, v in peers.get(e, {}).items() if m not in er["methods"]}
        for m, md in er["methods"].items():
            if m.split(":")[0] not in mine_prefix:
                continue
            for c in ("30", "100"):
                mine = md["rescored"].get(c)
                if not mine:
                    continue
                for pm, pv in sorted(theirs.items()):
                    if pm.split(":")[0] in mine_prefix or c not in pv["rescored"]:
                        continue
                    o = pv["rescored"][c]
                    rows.append({"emotion": e, "method": m, "peer": pm, "at": int(c), "mine": mine, "theirs": o,
                                 "pass": mine[0] >= o[0], "overlap": not (mine[1] > o[2] or o[1] > mine[2])})
        # trials to 95% of the best median final value over this run's methods and the peers
        finals = [v["observed"]["100"][0] for v in peers.get(e, {}).values() if "100" in v["observed"]]
        ref = max([er["reference"]] + finals)
        for m, md in er["methods"].items():
            rows.append({"emotion": e, "method": m, "threshold": 0.95 * ref, "n_trials": er["n_trials"],
                         "trials_to_95": trials_to(md["median_curve"], 0.95 * ref)})
    return rows


def print_peer_targets(rows, out=sys.stdout):
    """peer_targets()'s rows, as text."""
    w = out.write
    w("\nre-scored medians [IQR] against the published peers (PASS: >=; ~: the IQRs overlap)\n")
    for r in rows:
        if "threshold" in r:
            w("  %-9s %-62s trials to %.3f (95%% of the best median final value, peers included): %s\n"
              % (r["emotion"], r["method"], r["threshold"], r["trials_to_95"] or ">%d" % r["n_trials"]))
            continue
        w("  %s %s %-9s %-62s @%-3d %s vs %-12s %s\n" % (
            "PASS" if r["pass"] else "MISS", "~" if r["overlap"] else " ", r["emotion"], r["method"],
            r["at"], fmt(r["mine"]), r["peer"], fmt(r["theirs"])))


def plot(report, folder):
    """One PNG per emotion into folder (best-so-far curves and the re-scored values); returns their paths."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    os.makedirs(folder, exist_ok=True)
    paths = []
    for e, er in report["emotions"].items():
        fig, (ax, bx) = plt.subplots(1, 2, figsize=(12, 4.6), gridspec_kw={"width_ratios": [3, 2]})
        ms = list(er["methods"])
        for m in ms:
            md = er["methods"][m]
            x = np.arange(1, len(md["median_curve"]) + 1)
            c = COLORS.get(m) or "C%d" % (ms.index(m) % 10)
            ax.plot(x, md["median_curve"], color=c, label="%s (n=%d)" % (m, md["n_runs"]), lw=2)
            ax.fill_between(x, md["q25_curve"], md["q75_curve"], color=c, alpha=0.15, lw=0)
        ax.axhline(er["threshold"], color="k", ls=":", lw=1, label="95%% of best median (%.3f)" % er["threshold"])
        ax.set_xlabel("trial")
        ax.set_ylabel("best observed P(%s) so far" % e)
        ax.set_title("%s: best so far, median and quartiles" % e)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="best")
        cps = er["checkpoints"]
        width = 0.8 / max(1, len(ms))
        for j, m in enumerate(ms):
            md = er["methods"][m]
            xs, med, lo, hi = [], [], [], []
            for i, cp in enumerate(cps):
                v = md["rescored"].get(str(cp))
                if v:
                    xs.append(i + (j - (len(ms) - 1) / 2.0) * width)
                    med.append(v[0])
                    lo.append(v[0] - v[1])
                    hi.append(v[2] - v[0])
            bx.errorbar(xs, med, yerr=[lo, hi], fmt="o", color=COLORS.get(m) or "C%d" % (j % 10), capsize=3, label=m)
        bx.legend(fontsize=7, loc="best")
        bx.set_xticks(range(len(cps)))
        bx.set_xticklabels(["@%d" % c for c in cps])
        bx.set_ylabel("best trial re-scored (held-out frames)")
        bx.set_title("the chosen expression, re-filmed")
        bx.grid(alpha=0.3, axis="y")
        fig.tight_layout()
        p = os.path.join(folder, "convergence_%s.png" % e)
        fig.savefig(p, dpi=110)
        plt.close(fig)
        paths.append(p)
    return paths


def write_csv(results, path):
    """Every trial of every run, one CSV row each."""
    import csv
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["emotion", "method", "seed", "trial", "phase", "objective", "best_so_far",
                    "model_s", "eval_s"] + ["p%02d" % i for i in range(len(results[0]["params"][0]))])
        for r in results:
            b = best_so_far(r["objectives"])
            for t, (p, y) in enumerate(zip(r["params"], r["objectives"])):
                w.writerow([r["emotion"], r["method"], r["seed"], t + 1, r["phases"][t],
                            "" if y is None else "%.6f" % y, "" if np.isnan(b[t]) else "%.6f" % b[t],
                            "%.4f" % r["model_s"][t], "%.4f" % r["eval_s"][t]] + p)


def load_jsonl(path):
    """The per-run records kept in path (a half-written last line is skipped)."""
    out = []
    if os.path.exists(path):
        with open(path) as f:
            for line in f:
                line = line.strip()
                if line:
                    try:
                        out.append(json.loads(line))
                    except ValueError:
                        pass   # a half-written last line
    return out


def main(argv=None):
    """The command line (see the module's docstring)."""
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--emotions", default="sadness,happiness,surprise,fear")
    p.add_argument("--seeds", type=int, default=10, help="runs per method and emotion (seeds 0..N-1); "
                   "with --report-only, only seeds below N are reported")
    p.add_argument("--first-seed", type=int, default=0, help="the first seed run and reported (seeds "
                   "K..N-1): more seeds for methods whose first ones are in another file")
    p.add_argument("--trials", type=int, default=100)
    p.add_argument("--methods", default=",".join(DEFAULT_METHODS),
                   help="comma separated; also %s; borfeo:kappa=1.0 style variants" % ", ".join(KNOWN))
    p.add_argument("--workers", type=int, default=1, help="processes (<= 2 on the shared machine)")
    p.add_argument("--out", default=None, help="prefix of <out>.jsonl (one line per run, resumable), "
                   "<out>.json (summary) and <out>.csv (every trial); default /tmp/borfeo_bench/sample_efficiency")
    p.add_argument("--plots", default=None, help="folder for convergence_<emotion>.png (default docs/images; "
                   "with --quick the --out folder)")
    p.add_argument("--rescore", type=int, default=8, help="held-out frames to re-score each best trial")
    p.add_argument("--noise", type=float, default=common.DEFAULT_CAMERA["noise"])
    p.add_argument("--lighting-jitter", type=float, default=common.DEFAULT_CAMERA["lighting_jitter"])
    p.add_argument("--head-motion", type=float, default=common.DEFAULT_CAMERA["head_motion"])
    p.add_argument("--face-lock", action="store_true", help="lock the face box found on the neutral "
                   "frame for every evaluation (a fixed-head robot's run; no frame loses its face)")
    p.add_argument("--worn-face", type=float, default=0.0, metavar="AMOUNT",
                   help="film on a face whose actuator gains wore (each x U[1-AMOUNT, 1+AMOUNT/2], "
                   "seeded); borfeo:prior_trials=N warm-starts from N trials on the unworn face")
    p.add_argument("--quick", action="store_true", help="smoke run: 1 emotion, 2 seeds, 30 trials")
    p.add_argument("--fresh", action="store_true", help="ignore runs already in <out>.jsonl")
    p.add_argument("--peers-md", metavar="MD", help="compare with the per-emotion tables published "
                   "there (e.g. docs/benchmarks.md) for methods not in this run")
    p.add_argument("--report-only", metavar="JSONL", help="only re-make tables and plots from a .jsonl")
    args = p.parse_args(argv)
    if args.quick:
        args.emotions, args.seeds, args.trials = args.emotions.split(",")[0], 2, 30
    out = args.out or ("/tmp/borfeo_bench/quick" if args.quick else "/tmp/borfeo_bench/sample_efficiency")
    if args.report_only:
        out = args.report_only[:-len(".jsonl")] if args.report_only.endswith(".jsonl") else args.report_only
    os.makedirs(os.path.dirname(os.path.abspath(out)), exist_ok=True)
    plots = args.plots or (os.path.dirname(os.path.abspath(out)) if args.quick
                           else os.path.join(common.ROOT, "docs", "images"))
    jsonl = out + ".jsonl"
    camera = {"noise": args.noise, "lighting_jitter": args.lighting_jitter, "head_motion": args.head_motion}

    if not args.report_only:
        emotions = [e.strip() for e in args.emotions.split(",") if e.strip()]
        methods = method_list(args.methods)
        for m in methods:
            parse_method(m)
        for e in emotions:
            EMOTIONS.index(e)
        if args.fresh and os.path.exists(jsonl):
            os.remove(jsonl)
        done = {(r["emotion"], r["method"], r["seed"], r["n_trials"]) for r in load_jsonl(jsonl)}
        # Interleaved, so a cut-short run still has every method at the first seeds.
        jobs = [(e, m, s, args.trials, args.rescore) for s in range(args.first_seed, args.seeds) for e in emotions
                for m in methods if (e, m, s, args.trials) not in done]
        print("%d runs to do (%d already in %s); camera %s; %d worker(s)"
              % (len(jobs), len(done), jsonl, camera, args.workers), flush=True)
        t0 = time.time()
        with open(jsonl, "a") as f:
            def keep(r, k):
                f.write(json.dumps(r) + "\n")
                f.flush()
                b = best_so_far(r["objectives"])
                el = time.time() - t0
                print("[%d/%d %5.0fs, eta %4.0fs] %-9s %-14s seed %d: best %.3f, re-scored %.3f, %.0f s"
                      % (k, len(jobs), el, el / k * (len(jobs) - k), r["emotion"], r["method"], r["seed"],
                         np.nanmax(b), r["rescored"].get(str(r["n_trials"]), {}).get("mean", float("nan")),
                         r["wall_s"]), flush=True)
            if args.workers <= 1:
                _init_worker(camera, args.face_lock, args.worn_face)
                for k, j in enumerate(jobs, 1):
                    keep(run_job(j), k)
            else:
                import multiprocessing as mp
                from concurrent.futures import ProcessPoolExecutor, as_completed
                with ProcessPoolExecutor(args.workers, mp_context=mp.get_context("spawn"), initializer=_init_worker,
                                         initargs=(camera, args.face_lock, args.worn_face)) as ex:
                    futs = [ex.submit(run_job, j) for j in jobs]
                    for k, fu in enumerate(as_completed(futs), 1):
                        keep(fu.result(), k)
        print("done in %.0f s" % (time.time() - t0), flush=True)

    results = [r for r in load_jsonl(jsonl) if args.first_seed <= r["seed"] < args.seeds]
    if not args.report_only:
        wanted = set(method_list(args.methods))
        results = [r for r in results if r["n_trials"] == args.trials and r["method"] in wanted
                   and r["emotion"] in args.emotions.split(",")]
    if not results:
        print("no results")
        return 1
    report = analyse(results)
    report["machine"] = common.machine()
    report["versions"] = common.versions("numpy", "skopt", "sklearn", "bayes_opt", "optuna", "torch")
    report["camera"] = camera
    report["argv"] = sys.argv[1:]
    print_report(report)
    if args.peers_md:
        report["peer_targets"] = peer_targets(report, read_peers(args.peers_md))
        print_peer_targets(report["peer_targets"])
    with open(out + ".json", "w") as f:
        json.dump(report, f, indent=1)
    write_csv(results, out + ".csv")
    with open(out + ".md", "w") as f:
        f.write(markdown(report))
    paths = plot(report, plots)
    print("\nwrote %s.json, %s.csv, %s.md, %s" % (out, out, out, ", ".join(paths)))
    return 0


def method_list(text):
    """'a;b:k=1,j=2' or 'a,b:k=1' -> the method specs ('a;b' when a variant has several keys)."""
    return _rejoin_variants([m.strip() for m in text.split(";" if ";" in text else ",")])


def _rejoin_variants(items):
    """'borfeo:kappa=1,n_initial=20' was split at its commas: glue k=v pieces back on."""
    out = []
    for it in items:
        if out and "=" in it and ":" not in it and ":" in out[-1]:
            out[-1] += "," + it
        elif it:
            out.append(it)
    return out


if __name__ == "__main__":
    sys.exit(main())
