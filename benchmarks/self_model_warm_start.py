#!/usr/bin/env python3
"""Every trial teaches every emotion: one babble run, then short runs (no ROS).

A plain script, not a test. On the simulated Nikola (common.BlackBox, the face box
locked), per seed:

1. a babble run of --babble trials, as `mode:=babble` films them (run/babble.py: the six
   prototypes, the seeded Sobol sequence, then each emotion's search in turn), keeping
   every trial's seven scores;
2. per target (fear, happiness, sadness, surprise, a mix happiness:0.6,surprise:0.4, and
   imitate: the seven scores minixception gives a photo of a surprised face) a run from
   scratch of --scratch trials: the launch's optimizer (common.make_borfeo, the
   prototype as trial 1, as run_loop seeds it);
3. per target two short runs that start from the babble run, each with the change test of
   run/prior_check.py after the run's first trials: the launch's warm start
   (warm_start:=prior_mean: the self-model fitted on the babble trials as the GP's prior
   mean, the GP told only the run's own trials: `prior_mean`) and warm_start:=told (every
   babble trial told, its objective recomputed from the logged scores as prior_runs does:
   `warm`).

Each run's best-so-far trial (by its observed value) is re-filmed on --rescore held-out
frames (the same frames for every method; not counted as trials). The reference of a seed
and target is the from-scratch run's best after --scratch trials, re-scored; a run reaches
it at the first trial whose best so far re-scores at >= 95% of it. A short run stops there
or at its cap (--cap).

The same on a twin face (scripts/make_face_twin from py-feat's sample photo
single_face.jpg, the emotions only), and on the worn face (common.BlackBox.wear_out(0.4,
seed 16)) with stale data: the babble run filmed before the wear, the short runs after it,
all --worn-cap trials long, compared with from-scratch runs on the worn face at 30 and 100
trials. With --cost: what the warm start's model costs at 200, 500 and 1,000 earlier
trials (the told fit, then ask + tell per trial) against the self-model's fit and the
prior-mean runs' ask + tell.

    .venv/bin/python benchmarks/self_model_warm_start.py --quick
    nice -n 10 .venv/bin/python benchmarks/self_model_warm_start.py --cost --out /tmp/borfeo_bench/warm_start
    .venv/bin/python benchmarks/self_model_warm_start.py --report-only /tmp/borfeo_bench/warm_start.jsonl

Every finished (face, seed) is one line of <out>.jsonl (a rerun skips it); <out>.json
holds the summary and <out>.md its tables.
"""

import argparse
import json
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import common  # noqa: E402  (inserts <repo>/src into sys.path)

common.single_thread()

import numpy as np  # noqa: E402

import sample_efficiency as se  # noqa: E402  (trials_to, q3, load_jsonl)

EMOTION_TARGETS = ("fear", "happiness", "sadness", "surprise")
MIX = "happiness:0.6,surprise:0.4"
PROFILE_PHOTO = "0-f1-su-ph.jpg"      # py-feat's sample photo of a surprised face
TWIN_PHOTO = "single_face.jpg"        # py-feat's sample photo the twin is made from
WEAR, WEAR_SEED = 0.4, 16             # sample_efficiency.py --worn-face's wear
ALL_TARGETS = EMOTION_TARGETS + ("mix", "imitate")
FACES = ("nikola", "twin", "worn")
METHODS = ("scratch", "warm", "prior_mean")
LAUNCH = "prior_mean"                 # the method the launch's warm start is (warm_start:=prior_mean)
SHARE = 0.95                          # a run reaches a target at 95% of the from-scratch best
GOAL_TRIALS, GOAL_TRIALS_VECTOR = 10, 15   # the trials a short run should need (an emotion; a mix or imitation)
BABBLE_TURNS = ("round", "gain")      # the babble's search: the launch's round of the six, or proposers/gain_turns.py


class Target:
    """One run's objective: an emotion's score, a mix or an imitation (objective.objective_value)."""

    def __init__(self, name, emotion, kind="target", vector=None):
        self.name, self.emotion, self.kind = name, emotion, kind
        self.vector = None if vector is None else [float(v) for v in vector]

    def value(self, scores):
        """The objective of seven scores."""
        from borfeo_ros.run.objective import objective_value
        return objective_value(scores, self.emotion, self.kind, vector=self.vector)

    def describe(self):
        """For the record."""
        return {"name": self.name, "emotion": self.emotion, "kind": self.kind, "vector": self.vector}


def photo_profile():
    """The seven scores minixception gives PROFILE_PHOTO (the face found by its detector)."""
    import cv2

    from borfeo_ros.scoring import make_backend
    from borfeo_ros.scoring.samples import sample_photo
    r = make_backend("minixception", num_threads=1).score(cv2.imread(sample_photo(PROFILE_PHOTO)))
    if not r.face_found:
        raise RuntimeError("no face found in %s: no imitation profile" % PROFILE_PHOTO)
    return [float(v) for v in r.scores]


def targets(names, profile):
    """The Target of each name: an emotion, 'mix' or 'imitate'."""
    from borfeo_ros.run.objective import parse_mix, vector_emotion
    out = []
    for n in names:
        if n == "mix":
            w = parse_mix(MIX)
            out.append(Target("mix", vector_emotion(w), "mix", w))
        elif n == "imitate":
            out.append(Target("imitate", vector_emotion(profile), "imitate", profile))
        else:
            out.append(Target(n, n))
    return out


def twin_face_file(folder):
    """A face file for the twin in `folder` (made there first if missing): config/nikola_face.yaml
    with the twin as its base face, its other data paths made absolute."""
    import yaml

    from borfeo_ros.scoring.samples import sample_photo
    from borfeo_ros.simface.twin import META_FILE, make_twin
    twin = os.path.join(folder, "twin")
    if not os.path.isfile(os.path.join(twin, META_FILE)):
        make_twin(sample_photo(TWIN_PHOTO), twin, source="py-feat sample %s" % TWIN_PHOTO)
    with open(os.path.join(common.ROOT, "config", "nikola_face.yaml")) as f:
        cfg = yaml.safe_load(f)
    cfg["base_face"] = os.path.abspath(twin)
    setup = cfg.get("calibration_setup") or {}
    if setup.get("data"):
        setup["data"] = os.path.join(common.ROOT, setup["data"])
    path = os.path.join(folder, "twin_face.yaml")
    with open(path, "w") as f:
        yaml.safe_dump(cfg, f, sort_keys=False)
    return path


def black_box(face, work):
    """The simulated face a job films: Nikola, the twin, or Nikola worn."""
    box = common.BlackBox(lock_face_box=True, face_config=twin_face_file(work) if face == "twin" else None)
    if face == "worn":
        box.wear_out(WEAR, seed=WEAR_SEED)
    return box


def frame_seed(face, method, target, seed, trial):
    """The camera-noise seed of one trial: differs per face, method, target, seed and trial."""
    return 100_000_000 + face * 20_000_000 + method * 4_000_000 + target * 500_000 + seed * 1000 + trial


class Rescorer:
    """A pose's mean objective over k held-out frames (the same frames for every method of a
    face and target; a lost face counts 0), cached per pose."""

    def __init__(self, box, target, face_i, target_i, k):
        self.box, self.target, self.k = box, target, int(k)
        self.seeds = [900_000_000 + face_i * 1_000_000 + target_i * 1000 + j for j in range(self.k)]
        self.cache = {}

    def __call__(self, params):
        key = tuple(int(v) for v in params)
        if key not in self.cache:
            values = self.box.space.to_values(list(key))
            vals = []
            for s in self.seeds:
                scores, found = self.box.scores(values, s)
                vals.append(self.target.value(scores) if found else 0.0)
            self.cache[key] = float(np.mean(vals))
        return self.cache[key]


class Run:
    """One run's trials: params, observed objectives (None: no face), the re-scored value of the best
    so far after each trial, and the optimizer's seconds per trial (ask + tell)."""

    def __init__(self):
        self.params, self.objectives, self.rescored, self.model_s = [], [], [], []
        self._best = None

    def add(self, params, y, rescorer, model_s):
        """Record one trial and re-score the best so far if it changed."""
        self.params.append([int(v) for v in params])
        self.objectives.append(y)
        self.model_s.append(model_s)
        if y is not None and (self._best is None or y > self.objectives[self._best]):
            self._best = len(self.objectives) - 1
        self.rescored.append(None if self._best is None else rescorer(self.params[self._best]))

    def record(self, **extra):
        """The per-run record."""
        return dict(objectives=self.objectives, rescored=self.rescored,
                    model_s=[round(s, 4) for s in self.model_s], n_trials=len(self.objectives), **extra)


def babble(box, library, seed, n, face_i, space_filling=None, turns="round", emotions=None, options=None):
    """A babble run of n trials as mode:=babble films them (the six prototypes, `space_filling`
    points of BabbleProposer's Sobol sequence, then its search with the launch's optimizer per
    emotion; None: RunConfig's babble_space_filling; `turns` gain: the variant of
    proposers/gain_turns.py; `emotions`: the search's round of those only, the variant of
    proposers/focused_babble.py; `options`: its optimizers' settings on top of the launch's
    optimizer's, the launch's babble with babble.SEARCH_OPTIONS, which main puts in the config):
    {xs, scores, hidden, phases, search_ask_s}
    of the poses that showed the face and those that hid it."""
    from borfeo_ros.run.babble import TARGETS, BabbleProposer, prototype_seeds
    from borfeo_ros.run.config import RunConfig
    space = box.space
    seeds = [space.from_values(values) for _, values in prototype_seeds(library)]
    filling = RunConfig().babble_space_filling if space_filling is None else space_filling
    if turns not in BABBLE_TURNS:
        raise ValueError("turns must be one of %s, got %r" % (", ".join(BABBLE_TURNS), turns))
    from proposers.focused_babble import FocusedBabble
    from proposers.gain_turns import GainTurnsBabble
    kwargs = dict(seed=seed, search_after=len(seeds) + filling,
                  make_optimizer=lambda: common.make_borfeo(space, seed=seed, **(options or {})))
    if emotions is not None and tuple(emotions) != TARGETS:
        if turns != "round":
            raise ValueError("a babble of some emotions takes them in a round, not by %r" % turns)
        proposer = FocusedBabble(space, emotions=emotions, **kwargs)
    else:
        proposer = (GainTurnsBabble if turns == "gain" else BabbleProposer)(space, **kwargs)
    xs, scores, hidden, phases, ask_s = [], [], [], [], []
    for t in range(n):
        t0 = time.perf_counter()
        params, phase = (seeds.pop(0), "seed") if seeds else proposer.ask()
        if phase == "model":
            ask_s.append(time.perf_counter() - t0)
        s, found = box.scores(space.to_values(params), frame_seed(face_i, 0, 0, seed, t))
        phases.append(phase)
        if found:
            proposer.tell_scores(params, s)
            xs.append([int(v) for v in params])
            scores.append([float(v) for v in s])
        else:
            proposer.mark_face_hidden(params)
            hidden.append([int(v) for v in params])
    return {"xs": xs, "scores": scores, "hidden": hidden, "phases": phases, "search_ask_s": ask_s}


def launch_optimizer(space, seed, **options):
    """The launch's optimizer with the prototype as its one seed trial."""
    return common.make_borfeo(space, seed=seed, n_seeds=1, **options)


def prior_mean_optimizer(space, seed, model, target, xs, ys, hidden=(), **options):
    """The launch's optimizer with warm_start:=prior_mean: the self-model `model` of the earlier
    trials `xs` (their values `ys` for `target`) as the GP's prior mean (run/prior_mean.py);
    `options` on top of the launch's settings (a variant)."""
    from borfeo_ros.run.prior_mean import self_model_prior
    opt = launch_optimizer(space, seed, **options)
    opt.warm_start(xs, ys, hidden, prior_mean=self_model_prior(model, opt.warp, target.emotion, target.kind,
                                                               target.vector))
    return opt


def prior_watch(opt):
    """The launch's test of a warm start against the run's own trials (run/prior_check.py:
    after RunConfig.prior_check_after trials, the earlier ones dropped if the face changed), and
    the list its verdicts go to."""
    from borfeo_ros.run.config import RunConfig
    from borfeo_ros.run.prior_check import PriorWatch
    verdicts = []
    after = RunConfig().prior_check_after
    watch = PriorWatch(opt, after, lambda v, i: verdicts.append(dict(v.record(), index=i))) if after else None
    return watch, verdicts


def drive(box, library, opt, target, n, fseed, rescorer, stop_at=None, watch=None, prior=None):
    """n trials of `opt` on `target` (first the seeds the launch films, runner.seeds_for's: the
    prototype and, after a warm start from `prior` (xs, ys), the earlier trial of the highest
    value), stopping early once the best so far re-scores at stop_at or more; `watch`
    (prior_watch) sees each trial as the loop's on_trial does: a Run."""
    from borfeo_ros.run.config import RunConfig
    from borfeo_ros.run.prior_runs import PriorTrials
    from borfeo_ros.run.runner import seeds_for
    space = box.space
    run = Run()
    told = None
    if prior is not None:
        told = PriorTrials()
        told.xs, told.ys = [[int(v) for v in x] for x in prior[0]], [float(y) for y in prior[1]]
    seeds = [space.from_values(v) for _, v in seeds_for(RunConfig(emotion=target.emotion), library, space, told)]
    for t in range(n):
        t0 = time.perf_counter()
        params = seeds[t] if t < len(seeds) else opt.ask()[0]
        t_ask = time.perf_counter() - t0
        scores, found = box.scores(space.to_values(params), fseed(t))
        y = target.value(scores) if found else None
        t1 = time.perf_counter()
        if y is None:
            opt.mark_face_hidden(params)
        else:
            opt.tell(params, y)
        if watch is not None:
            watch.observe({"status": "ok" if y is not None else "failed", "params": params, "objective": y,
                           "index": t})
        run.add(params, y, rescorer, t_ask + time.perf_counter() - t1)
        if stop_at is not None and run.rescored[-1] is not None and run.rescored[-1] >= stop_at:
            break
    return run


def reached_at(rescored, threshold):
    """The trial (from 1) at which a re-scored best-so-far first reaches threshold (None: never)."""
    return se.trials_to([-1.0 if v is None else v for v in rescored], threshold)


def reusable_scratch(path, cfg):
    """{(face, seed, target): its from-scratch record} of the jobs in an earlier <out>.jsonl that ran
    with this run's from-scratch budget and re-scoring (a from-scratch run does not depend on the
    babble run: the same seed, frames and re-scored frames give the same run)."""
    out = {}
    for j in se.load_jsonl(path):
        if j["config"]["scratch"] != cfg["scratch"] or j["config"]["rescore"] != cfg["rescore"]:
            continue
        for name, t in j["targets"].items():
            out[(j["face"], j["seed"], name)] = t["scratch"]
    return out


def run_job(face, seed, cfg, work, profile, reuse=None):
    """One face and seed: the babble run, then per target the three methods (the from-scratch run
    taken from `reuse`, reusable_scratch's, where it has it); its record."""
    from borfeo_ros.run.self_model import SelfModel
    t_job = time.perf_counter()
    face_i = FACES.index(face)
    box = black_box(face, work)
    library = common.expression_library(box.robot)
    space = box.space
    # The worn face's stale data: babble filmed on Nikola before the wear (the nikola job's frames).
    babble_box = black_box("nikola", work) if face == "worn" else box
    data = babble(babble_box, library, seed, cfg["babble"], 0 if face == "worn" else face_i,
                  cfg.get("babble_space_filling"), cfg.get("babble_turns", "round"), cfg.get("babble_emotions"),
                  cfg.get("babble_options"))
    t0 = time.perf_counter()
    model = SelfModel(data["xs"], data["scores"], space.bounds, seed=seed)
    fit_s = time.perf_counter() - t0
    names = cfg["targets"] if face == "nikola" and seed < cfg.get("vector_seeds", seed + 1) else \
        [n for n in cfg["targets"] if n in EMOTION_TARGETS]
    worn = face == "worn"
    cap = cfg["worn_cap"] if worn else cfg["cap"]
    out = {"face": face, "seed": seed, "babble": {"n": cfg["babble"], "hidden": len(data["hidden"]),
                                                  "phases": data["phases"],
                                                  "search_ask_s": [round(v, 4) for v in data["search_ask_s"]]},
           "self_model_fit_s": fit_s, "targets": {}}
    for tgt in targets(names, profile):
        ti = ALL_TARGETS.index(tgt.name)
        rescorer = Rescorer(box, tgt, face_i, ti, cfg["rescore"])
        seeds_of = lambda m: (lambda t: frame_seed(face_i, m, ti, seed, t))  # noqa: E731
        scratch = (reuse or {}).get((face, seed, tgt.name))
        if scratch is None:
            scratch = drive(box, library, launch_optimizer(space, seed), tgt, cfg["scratch"], seeds_of(1),
                            rescorer).record()
        ref = scratch["rescored"][-1]
        thr = SHARE * ref
        # the babble run's own best for this target (the objective recomputed from its scores), re-filmed
        ys = [tgt.value(s) for s in data["scores"]]
        babble_best = rescorer(data["xs"][int(np.argmax(ys))])
        stop = None if worn else thr
        t0 = time.perf_counter()
        warm_opt = launch_optimizer(space, seed, **cfg.get("warm_options", {}))
        warm_opt.warm_start(data["xs"], ys, data["hidden"])
        warm_fit = time.perf_counter() - t0
        watch, verdicts = prior_watch(warm_opt) if cfg.get("prior_check") else (None, None)
        warm = drive(box, library, warm_opt, tgt, cap, seeds_of(2), rescorer, stop, watch, (data["xs"], ys))
        pm_opt = prior_mean_optimizer(space, seed, model, tgt, data["xs"], ys, data["hidden"],
                                      **cfg.get("prior_mean_options", {}))
        pm_watch, pm_verdicts = prior_watch(pm_opt) if cfg.get("prior_check") else (None, None)
        pm = drive(box, library, pm_opt, tgt, cap, seeds_of(3), rescorer, stop, pm_watch, (data["xs"], ys))
        out["targets"][tgt.name] = {
            "target": tgt.describe(), "reference": ref, "threshold": thr, "babble_best": babble_best,
            "scratch": dict(scratch, reached=reached_at(scratch["rescored"], thr)),
            "warm": warm.record(reached=reached_at(warm.rescored, thr), warm_start_s=warm_fit,
                                prior_check=verdicts),
            "prior_mean": pm.record(reached=reached_at(pm.rescored, thr), prior_check=pm_verdicts)}
    out["wall_s"] = time.perf_counter() - t_job
    out["evaluations"] = box.n_evaluations + (babble_box.n_evaluations if babble_box is not box else 0)
    return out


# ---- the cost of the model at 200, 500 and 1,000 earlier trials ---------------------------------
# Told, every trial refits a GP on all the earlier ones (seconds each at 1,000), so fewer of them
# are timed than of the prior-mean runs.
TOLD_COST_TRIALS = 3


def cost(sizes, trials, work):
    """Per size: the warm start's told fit and its ask + tell per trial (prior_cost.measure, the
    launch's optimizer), the self-model's fit and the prior-mean run's ask + tell per trial
    (fear; seconds, medians over `trials`, at most TOLD_COST_TRIALS of the told runs, and the
    prior mean's slowest). The earlier trials are the prototypes and Sobol points (a babble's
    search told 1,000 trials would take hours): what a fit costs depends on how many trials it
    is told, not on which."""
    from borfeo_ros.run.self_model import SelfModel
    from prior_cost import measure
    box = black_box("nikola", work)
    library = common.expression_library(box.robot)
    data = babble(box, library, 0, max(sizes), 0, space_filling=max(sizes))    # no search: no options
    tgt = Target("fear", "fear")
    rescorer = Rescorer(box, tgt, 0, 0, 1)
    rows = []
    for n in sizes:
        xs, sc = data["xs"][:n], data["scores"][:n]
        told_fit, asks, tells, _ = measure(box, tgt.emotion, xs, [tgt.value(s) for s in sc],
                                           min(trials, TOLD_COST_TRIALS))
        t0 = time.perf_counter()
        model = SelfModel(xs, sc, box.space.bounds, seed=0)
        sm_fit = time.perf_counter() - t0
        ys = [tgt.value(s) for s in sc]
        pm = drive(box, library, prior_mean_optimizer(box.space, 0, model, tgt, xs, ys), tgt, trials + 1,
                   lambda t: 71_000_000 + t, rescorer)
        rows.append({"earlier_trials": len(xs), "warm_start_fit_s": told_fit,
                     "warm_per_trial_s": float(np.median([a + t for a, t in zip(asks, tells)])),
                     "self_model_fit_s": sm_fit, "prior_mean_per_trial_s": float(np.median(pm.model_s[1:])),
                     "prior_mean_slowest_trial_s": float(np.max(pm.model_s[1:])),
                     "load_average": os.getloadavg()[0]})
        print("  %5d earlier trials: warm start fit %.2f s, then %.2f s a trial; self-model fit %.2f s, "
              "prior mean %.2f s a trial (slowest %.2f s), load %.1f" % (
                  len(xs), told_fit, rows[-1]["warm_per_trial_s"], sm_fit, rows[-1]["prior_mean_per_trial_s"],
                  rows[-1]["prior_mean_slowest_trial_s"], rows[-1]["load_average"]), flush=True)
    return rows


# ---- the summary --------------------------------------------------------------------------------
def within(reached, cap):
    """A trials-to figure of a run that went on past `cap` (an earlier, longer cap): None beyond it."""
    return reached if reached is not None and reached <= cap else None


def q3_trials(values, cap):
    """(median, 25th, 75th percentile) of trials-to values, a run that never got there counted as cap + 1."""
    return se.q3([cap + 1 if v is None else v for v in values])


def fmt_trials(m, cap):
    """'median [q25-q75]', '>cap' where a figure is past the cap."""
    def one(v):
        return ">%d" % cap if v > cap else ("%.0f" % v if float(v).is_integer() else "%.1f" % v)
    return "%s [%s-%s]" % tuple(one(v) for v in m)


def summarize(jobs, cfg):
    """The figures: per face and target the trials each method needs, the re-scored values, the totals."""
    out = {"faces": {}, "config": cfg}
    for face in FACES:
        rows = [j for j in jobs if j["face"] == face]
        if not rows:
            continue
        cap = cfg["worn_cap"] if face == "worn" else cfg["cap"]
        fr = {"seeds": sorted(j["seed"] for j in rows), "targets": {},
              "self_model_fit_s": se.q3([j["self_model_fit_s"] for j in rows])}
        asks = [v for j in rows for v in j["babble"].get("search_ask_s") or []]
        if asks:
            fr["babble_search_ask_s"] = {"p50": float(np.median(asks)), "p95": float(np.percentile(asks, 95)),
                                         "max": float(np.max(asks))}
        for name in rows[0]["targets"]:
            tr = [j["targets"][name] for j in rows if name in j["targets"]]
            e = {"n": len(tr), "reference": se.q3([t["reference"] for t in tr]),
                 "babble_best": se.q3([t["babble_best"] for t in tr])}
            for m in METHODS:
                c = cfg["scratch"] if m == "scratch" else cap
                goal = GOAL_TRIALS_VECTOR if name in ("mix", "imitate") else GOAL_TRIALS
                e[m] = {"reached": q3_trials([within(t[m]["reached"], c) for t in tr], c),
                        "within_goal": sum(within(t[m]["reached"], goal) is not None for t in tr),
                        "reached_share": float(np.mean([t[m]["reached"] is not None for t in tr])),
                        "model_s_p50": float(np.median([s for t in tr for s in t[m]["model_s"][1:]] or [0.0]))}
                # the best so far after `cap` trials, re-scored (a short run that stopped earlier: its last)
                e[m]["rescored_at_cap"] = se.q3([t[m]["rescored"][min(cap, len(t[m]["rescored"])) - 1] for t in tr])
                for at in cfg["checkpoints"]:
                    vals = [t[m]["rescored"][at - 1] for t in tr if len(t[m]["rescored"]) >= at]
                    if len(vals) == len(tr):
                        e[m]["rescored@%d" % at] = se.q3(vals)
            e["warm_start_s"] = se.q3([t["warm"]["warm_start_s"] for t in tr])
            e["prior_check"] = {}
            for m in ("warm", "prior_mean"):
                verdicts = [v for t in tr for v in t[m].get("prior_check") or []]
                e["prior_check"][m] = {"tested": len(verdicts), "dropped": sum(v["changed"] for v in verdicts),
                                       "runs": len(tr)}
            fr["targets"][name] = e
        if face != "worn":
            # robot trials: babble + each target's short run until it got there, against each from-scratch run's
            # (the seeds that ran every target)
            rows = [j for j in rows if len(j["targets"]) == max(len(k["targets"]) for k in rows)]
            totals = {"seeds": [j["seed"] for j in rows]}
            for m in ("warm", "prior_mean"):
                totals[m] = se.q3([j["babble"]["n"] + sum(within(t[m]["reached"], cap) or cap + 1
                                                          for t in j["targets"].values()) for j in rows])
            totals["scratch"] = se.q3([sum(t["scratch"]["reached"] for t in j["targets"].values()) for j in rows])
            totals["targets"] = len(rows[0]["targets"])
            fr["totals"] = totals
        out["faces"][face] = fr
    return out


def markdown(summary, cost_rows=None):
    """The docs' tables of a summary."""
    cfg = summary["config"]
    L = []
    for face, fr in summary["faces"].items():
        cap = cfg["worn_cap"] if face == "worn" else cfg["cap"]
        L.append("**%s**, %d seeds (%s)" % (face, len(fr["seeds"]), ", ".join(map(str, fr["seeds"]))))
        L.append("")
        if face == "worn":
            cps = cfg["checkpoints"]
            L.append("| target | " + " | ".join("re-scored @%d: scratch / warm / prior mean" % c for c in cps)
                     + " | trials to 95%: warm / prior mean |")
            L.append("|---|" + "---|" * (len(cps) + 1))
            for name, e in fr["targets"].items():
                cells = [" / ".join("%.3f [%.3f-%.3f]" % e[m]["rescored@%d" % c] if "rescored@%d" % c in e[m]
                                    else "-" for m in METHODS) for c in cps]
                L.append("| %s | %s | %s / %s |" % (name, " | ".join(cells), fmt_trials(e["warm"]["reached"], cap),
                                                    fmt_trials(e["prior_mean"]["reached"], cap)))
        else:
            L.append("| target | from scratch @%d, re-scored | babble's best, re-scored | trials to 95%%: "
                     "warm | prior mean | from scratch | the launch's (prior mean) within %d (%d for mix, imitate) | "
                     "re-scored @%d: warm / prior mean / from scratch |" % (cfg["scratch"], GOAL_TRIALS,
                                                                          GOAL_TRIALS_VECTOR, cap))
            L.append("|---|---|---|---|---|---|---|---|")
            for name, e in fr["targets"].items():
                goal = GOAL_TRIALS_VECTOR if name in ("mix", "imitate") else GOAL_TRIALS
                L.append("| %s | %.3f [%.3f-%.3f] | %.3f [%.3f-%.3f] | %s | %s | %s | %s, %d of %d runs | %s |" % (
                    (name,) + tuple(e["reference"]) + tuple(e["babble_best"]) + (
                        fmt_trials(e["warm"]["reached"], cap), fmt_trials(e["prior_mean"]["reached"], cap),
                        fmt_trials(e["scratch"]["reached"], cfg["scratch"]),
                        "PASS" if e[LAUNCH]["reached"][0] <= goal else "MISS",
                        e[LAUNCH]["within_goal"], e["n"],
                        " / ".join("%.3f" % e[m]["rescored_at_cap"][0] for m in ("warm", "prior_mean", "scratch")))))
            t = fr["totals"]
            L.append("")
            L.append("Robot trials for the %d targets (%d seeds): babble + short runs, warm %s, prior mean %s; "
                     "from scratch %s." % (t["targets"], len(t["seeds"]), fmt_trials(t["warm"], 10 ** 6),
                                           fmt_trials(t["prior_mean"], 10 ** 6), fmt_trials(t["scratch"], 10 ** 6)))
        if "babble_search_ask_s" in fr:
            a = fr["babble_search_ask_s"]
            L.append("")
            L.append("The babble run's search: %.2f s an ask (median; 95th percentile %.2f s, at most %.2f s)."
                     % (a["p50"], a["p95"], a["max"]))
        said = []
        for m, runs in (("warm", "warm runs"), ("prior_mean", "prior-mean runs")):
            checks = [e["prior_check"][m] for e in fr["targets"].values()]
            if any(c["tested"] for c in checks):
                said.append("in %d of the %d %s, and dropped the earlier trials in %d" % (
                    sum(c["tested"] for c in checks), sum(c["runs"] for c in checks), runs,
                    sum(c["dropped"] for c in checks)))
        if said:
            L.append("")
            L.append("The change test (run/prior_check.py) ran %s." % "; ".join(said))
        L.append("")
    if cost_rows:
        L.append("| earlier trials | warm start: told fit | warm: ask + tell a trial | self-model fit "
                 "| prior mean: ask + tell a trial (slowest) |")
        L.append("|---:|---:|---:|---:|---:|")
        for r in cost_rows:
            L.append("| %d | %.2f s | %.2f s | %.2f s | %.2f s (%s) |" % (
                r["earlier_trials"], r["warm_start_fit_s"], r["warm_per_trial_s"], r["self_model_fit_s"],
                r["prior_mean_per_trial_s"], "%.2f s" % r["prior_mean_slowest_trial_s"]
                if "prior_mean_slowest_trial_s" in r else "-"))
        L.append("")
    return "\n".join(L)


def config(args):
    """The run's settings (--quick: tiny budgets, one seed of each face)."""
    if args.quick:
        return {"babble": 12, "scratch": 8, "cap": 4, "worn_cap": 6, "rescore": 2, "checkpoints": [3, 6],
                "seeds": {"nikola": 1, "twin": 1, "worn": 1}, "targets": ["fear", "mix", "imitate"],
                "cost_sizes": [20, 40], "cost_trials": 2}
    return {"babble": args.babble, "scratch": args.scratch, "cap": args.cap, "worn_cap": args.worn_cap,
            "vector_seeds": args.vector_seeds,
            "rescore": args.rescore, "checkpoints": [30, args.worn_cap],
            "seeds": {"nikola": args.seeds, "twin": args.twin_seeds, "worn": args.worn_seeds},
            "targets": list(ALL_TARGETS),
            "cost_sizes": [int(v) for v in args.cost_sizes.split(",")], "cost_trials": 10}


def job_order(seeds):
    """(face, seed) jobs: Nikola's seeds first (the main question), then the twin's and the worn
    face's, interleaved by seed (a run cut short has the first seeds of each)."""
    others = [(f, k) for k in range(max(seeds.values()) + 1) for f in FACES if f != "nikola" and k < seeds[f]]
    return [("nikola", k) for k in range(seeds["nikola"])] + others


def main(argv=None):
    """The command line (see the module's docstring)."""
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--seeds", type=int, default=10, help="seeds on Nikola")
    p.add_argument("--first-seed", type=int, default=0, help="leave out the seeds below this one (two processes "
                   "share the seeds; `cat` their <out>.jsonl into one for --report-only)")
    p.add_argument("--twin-seeds", type=int, default=10)
    p.add_argument("--worn-seeds", type=int, default=10)
    p.add_argument("--babble", type=int, default=200, help="trials of the babble run")
    p.add_argument("--scratch", type=int, default=100, help="trials of a run from scratch (the reference)")
    p.add_argument("--babble-space-filling", type=int, default=None, help="the babble run's Sobol trials after "
                   "the prototypes before its search (default: the launch's babble_space_filling; --babble or more: "
                   "a space-filling babble run)")
    p.add_argument("--babble-turns", choices=BABBLE_TURNS, default="round", help="how the babble's search "
                   "takes the emotions: the launch's round, or by the models' hoped-for gain (a variant)")
    p.add_argument("--babble-emotions", default=None, metavar="EMOTION,...", help="the emotions the babble's "
                   "search takes in turn (default: the launch's six; fewer: a variant)")
    p.add_argument("--reuse-scratch", metavar="JSONL", default=None, help="take the from-scratch runs from an "
                   "earlier <out>.jsonl of the same --scratch and --rescore (they do not depend on the babble run)")
    p.add_argument("--babble-options", default="", metavar="KEY=VALUE,...", help="the babble's optimizers with "
                   "these settings on top of the launch's babble.SEARCH_OPTIONS (a variant, e.g. "
                   "kappa_exploit_from=30: with the exploiting steps)")
    p.add_argument("--warm-options", default="", metavar="KEY=VALUE,...", help="the warm runs' optimizer with "
                   "these settings on top of the launch's (a variant, e.g. kappa=0.5)")
    p.add_argument("--prior-mean-options", default="", metavar="KEY=VALUE,...", help="the prior-mean runs' "
                   "optimizer with these settings on top of the launch's (a variant, e.g. kappa_exploit_from=1)")
    p.add_argument("--cap", type=int, default=15, help="most trials of a short run (Nikola, twin)")
    p.add_argument("--vector-seeds", type=int, default=5, help="the mix and imitate targets on Nikola's first "
                   "this many seeds (the emotions on all)")
    p.add_argument("--worn-cap", type=int, default=100, help="trials of a run on the worn face")
    p.add_argument("--rescore", type=int, default=6, help="held-out frames per re-scored pose")
    p.add_argument("--cost", action="store_true", help="first time the models at --cost-sizes earlier trials "
                   "(kept in <out>.cost.json for the summary)")
    p.add_argument("--cost-sizes", default="200,500,1000")
    p.add_argument("--out", default=None, help="prefix of <out>.jsonl, <out>.json, <out>.md "
                   "(default /tmp/borfeo_bench/self_model_warm_start; --quick: .../quick_warm_start)")
    p.add_argument("--faces", default=",".join(FACES), help="of %s" % ", ".join(FACES))
    p.add_argument("--targets", default=None, help="of %s (default: all; --quick: fear,mix,imitate)"
                   % ", ".join(ALL_TARGETS))
    p.add_argument("--no-prior-check", action="store_true", help="warm runs without the launch's test of the "
                   "earlier trials against their own (run/prior_check.py), which drops them if the face changed")
    p.add_argument("--quick", action="store_true", help="smoke run: tiny budgets, one seed per face")
    p.add_argument("--report-only", metavar="JSONL", help="only the summary of the jobs kept there")
    args = p.parse_args(argv)
    cfg = config(args)
    cfg["prior_check"] = not args.no_prior_check
    if args.warm_options:
        cfg["warm_options"] = common.parse_variant("borfeo:" + args.warm_options)[1]
    if args.prior_mean_options:
        cfg["prior_mean_options"] = common.parse_variant("borfeo:" + args.prior_mean_options)[1]
    from borfeo_ros.run.babble import SEARCH_OPTIONS
    # recorded in every job's config: a config without it is of a babble with the exploiting steps
    cfg["babble_options"] = dict(SEARCH_OPTIONS, **(common.parse_variant("borfeo:" + args.babble_options)[1]
                                                    if args.babble_options else {}))
    if args.babble_space_filling is not None:
        cfg["babble_space_filling"] = args.babble_space_filling
    if args.babble_turns != "round":
        cfg["babble_turns"] = args.babble_turns
    if args.babble_emotions:
        cfg["babble_emotions"] = [e.strip() for e in args.babble_emotions.split(",") if e.strip()]
    if "babble_space_filling" not in cfg:
        from borfeo_ros.run.config import RunConfig
        cfg["babble_space_filling"] = RunConfig().babble_space_filling
    faces = [f.strip() for f in args.faces.split(",") if f.strip()]
    for f in faces:
        if f not in FACES:
            p.error("--faces: %r is not one of %s" % (f, ", ".join(FACES)))
    cfg["seeds"] = {f: (n if f in faces else 0) for f, n in cfg["seeds"].items()}
    if args.targets:
        cfg["targets"] = [t.strip() for t in args.targets.split(",") if t.strip()]
    for t in cfg["targets"]:
        if t not in ALL_TARGETS:
            p.error("--targets: %r is not one of %s" % (t, ", ".join(ALL_TARGETS)))
    out = args.out or ("/tmp/borfeo_bench/quick_warm_start" if args.quick
                       else "/tmp/borfeo_bench/self_model_warm_start")
    if args.report_only:
        out = args.report_only[:-len(".jsonl")] if args.report_only.endswith(".jsonl") else args.report_only
    work = os.path.dirname(os.path.abspath(out))
    os.makedirs(work, exist_ok=True)
    jsonl = out + ".jsonl"
    profile = None
    cost_json = out + ".cost.json"
    if args.cost:
        # first, and kept: a cut-short run of the jobs still has them
        print("model cost (fear):", flush=True)
        with open(cost_json, "w") as f:
            json.dump(cost(cfg["cost_sizes"], cfg["cost_trials"], work), f, indent=1)
    if not args.report_only:
        profile = photo_profile()
        print("imitation profile (%s): %s" % (PROFILE_PHOTO, ", ".join("%.3f" % v for v in profile)), flush=True)
        done = {(j["face"], j["seed"]) for j in se.load_jsonl(jsonl)}
        todo = [j for j in job_order(cfg["seeds"]) if j not in done and j[1] >= args.first_seed]
        print("%d jobs to do (%d in %s)" % (len(todo), len(done), jsonl), flush=True)
        reuse = reusable_scratch(args.reuse_scratch, cfg) if args.reuse_scratch else None
        t0 = time.time()
        with open(jsonl, "a") as f:
            for k, (face, seed) in enumerate(todo, 1):
                r = run_job(face, seed, cfg, work, profile, reuse)
                r["profile"], r["config"] = profile, cfg
                f.write(json.dumps(r) + "\n")
                f.flush()
                print("[%d/%d %5.0f s] %-6s seed %d: %.0f s; reached (warm, prior mean, scratch): %s" % (
                    k, len(todo), time.time() - t0, face, seed, r["wall_s"], "; ".join(
                        "%s %s/%s/%s" % (n, t["warm"]["reached"], t["prior_mean"]["reached"],
                                         t["scratch"]["reached"]) for n, t in r["targets"].items())), flush=True)
    jobs = se.load_jsonl(jsonl)
    if args.report_only and jobs:
        cfg = dict(jobs[0]["config"])      # the settings the jobs ran with; a run that went on longer is cut
        for key in ("cap", "worn_cap"):
            cfg[key] = min(j["config"][key] for j in jobs)
        # a file a later run took to more seeds: all of them
        cfg["seeds"] = {f: max(j["config"]["seeds"][f] for j in jobs) for f in FACES}
    jobs = [j for j in jobs if j["seed"] < cfg["seeds"][j["face"]]]
    if not jobs:
        print("no results")
        return 1
    summary = summarize(jobs, cfg)
    summary["profile"] = jobs[0].get("profile")
    summary["machine"] = common.machine()
    summary["versions"] = common.versions("numpy", "skopt", "sklearn")
    summary["argv"] = sys.argv[1:] if argv is None else list(argv)
    cost_rows = None
    if os.path.exists(cost_json):
        with open(cost_json) as f:
            cost_rows = summary["cost"] = json.load(f)
    text = markdown(summary, cost_rows)
    print("\n" + text)
    with open(out + ".json", "w") as f:
        json.dump(summary, f, indent=1)
    with open(out + ".md", "w") as f:
        f.write(text)
    print("wrote %s.json, %s.md" % (out, out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
