#!/usr/bin/env python3
"""The human model proved on the simulated face: a rater panel that reads fear from the brows.

A plain script, not a test (one thread; about two minutes). Steps:

1. A simulated rater panel whose perception differs from the scorer's in a
   known way: for every emotion but fear a rater's impression is the
   scorer's score of the face (so there the raw score is right), but fear is
   read mostly from how far the brows are raised above the eyes (measured on
   the face's landmarks, `BROW_WEIGHT`), which the scorer's fear output
   largely ignores. A rater's rating is 1 + 6 * impression + their own bias
   + noise, rounded to 1..7.
2. A pilot study: `--faces` faces drawn at random from the optimized space
   plus the expression library's prototypes, each scored by the scorer (mean
   of 3 camera frames) and rated by `--raters` panel members; written as an
   export folder (manifest.csv with the seven scores, responses/ratings.csv,
   export.yaml) and fitted with fit_human_model (cross-validated by face).
3. Optimizations of fear, `--seeds` runs of `--trials` trials each, on the
   raw fear score (`objective:=target`) and on the fitted model
   (`objective:=human_model`, objective.model_objective_value), with the same
   optimizer settings and camera noise.
4. The panel rates each run's best face (the trial the run itself found
   best): 40 fresh raters, and the panel's noise-free mean.

    .venv/bin/python benchmarks/human_model.py --out /tmp/bench/human_model
    .venv/bin/python benchmarks/human_model.py --quick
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
import pandas as pd  # noqa: E402
import yaml  # noqa: E402

from borfeo_ros.emotions import EMOTIONS  # noqa: E402
from borfeo_ros.simface import topology as T  # noqa: E402

TARGET = "fear"
BROW_WEIGHT = 0.8          # the panel's fear impression: 0.8 brows, 0.2 the scorer's fear score
# Face-mesh landmarks: the brows' lower edge and the upper lids.
RIGHT_BROW, LEFT_BROW = [107, 66, 105, 63, 70], [336, 296, 334, 293, 300]
RIGHT_LID, LEFT_LID = 159, 386
RATER_SD, NOISE_SD = 0.4, 0.8
SCORE_FRAMES = 3


def _brow(lm):
    """How far the brows sit above the upper lids."""
    return ((lm[RIGHT_LID, 1] - lm[RIGHT_BROW, 1].mean()) + (lm[LEFT_LID, 1] - lm[LEFT_BROW, 1].mean())) / 2


def _corner_lift(lm):
    """How high the outer lip corners sit, measured from the eyes' outer corners (image y grows downwards)."""
    corners = (lm[T.OUTER_LIP_CORNER_RIGHT, 1] + lm[T.OUTER_LIP_CORNER_LEFT, 1]) / 2
    return (lm[33, 1] + lm[263, 1]) / 2 - corners


def _corner_drop(lm):
    """How far the outer lip corners sit below the lips' middle (an open jaw lowers both alike)."""
    corners = (lm[T.OUTER_LIP_CORNER_RIGHT, 1] + lm[T.OUTER_LIP_CORNER_LEFT, 1]) / 2
    return corners - (lm[13, 1] + lm[14, 1]) / 2


def _mouth_opening(lm):
    """The gap between the inner lips' middles."""
    return lm[14, 1] - lm[13, 1]


# What a panel can read an emotion from on the face's landmarks, each in units of the eyes' distance;
# Panel scales each to 0 at the neutral face and 1 at the expression library's strongest.
FEATURES = {"fear": _brow, "happiness": _corner_lift, "sadness": _corner_drop, "surprise": _mouth_opening}


class Panel:
    """Simulated raters: the scorer's impression, except where ``weights`` (emotion -> share) mix in a landmark
    feature the scorer misses (FEATURES); by default fear alone, read 80% from the brows."""

    def __init__(self, bb, weights=None):
        self.bb = bb
        self.weights = dict({TARGET: BROW_WEIGHT} if weights is None else weights)
        unknown = sorted(set(self.weights) - set(FEATURES))
        if unknown:
            raise ValueError("no landmark feature for %s (there are: %s)" % (", ".join(unknown), ", ".join(FEATURES)))
        self.neutral = self._raw(list(bb.robot.neutral))
        lib = common.expression_library(bb.robot)
        library = [self._raw(lib.get(n)) for n in lib.names()]
        # the most pronounced library expression of each feature is "fully" there
        self.full = {e: max(r[e] - self.neutral[e] for r in library) or 1.0 for e in self.weights}

    def _raw(self, values):
        lm = self.bb.face.landmarks(values)
        eyes = np.hypot(*(lm[263] - lm[33]))
        return {e: float(FEATURES[e](lm) / eyes) for e in self.weights}

    def features(self, values):
        """{emotion: 0 at the neutral face, 1 at the library's most pronounced (clipped to 0..1)} of the weighted
        emotions."""
        raw = self._raw(values)
        return {e: float(np.clip((raw[e] - self.neutral[e]) / self.full[e], 0.0, 1.0)) for e in self.weights}

    def brow_raise(self, values):
        """0 at the neutral face, 1 at the library's most raised brows (clipped to 0..1)."""
        return self.features(values)[TARGET]

    def impressions(self, values, scores):
        """The panel's seven impressions (0..1) of a face whose mean scores are ``scores``."""
        p = np.asarray(scores, float).copy()
        for e, f in self.features(values).items():
            k = EMOTIONS.index(e)
            p[k] = self.weights[e] * f + (1 - self.weights[e]) * p[k]
        return p

    def rate(self, impressions, n_raters, rng):
        """(n_raters, 7) integer ratings."""
        bias = rng.normal(0, RATER_SD, size=(n_raters, 1))
        latent = 1 + 6 * np.asarray(impressions)[None, :] + bias + rng.normal(0, NOISE_SD, (n_raters, 7))
        return np.clip(np.rint(latent), 1, 7).astype(int)

    @staticmethod
    def mean_rating(impressions):
        """The noise-free mean rating of the panel (before rounding)."""
        return 1 + 6 * np.asarray(impressions)


def mean_scores(bb, values, seed0):
    s = [bb.scores(values, seed=seed0 + i) for i in range(SCORE_FRAMES)]
    found = [x for x, f in s if f]
    return np.mean(found, axis=0) if found else None


def pilot_study(bb, panel, out, n_faces, n_raters, seed):
    """Write an export folder of random faces + prototypes rated by the panel; returns its path."""
    rng = np.random.default_rng(seed)
    lib = common.expression_library(bb.robot)
    faces = [("prototype", n, lib.get(n)) for n in lib.names() if n.startswith("prototype_") or n == "neutral"]
    for i in range(n_faces):
        p = [int(rng.integers(lo, hi + 1)) for lo, hi in bb.space.bounds]
        faces.append(("borfeo", "random_%03d" % i, bb.space.to_values(p)))
    rows, ratings = [], []
    for j, (cond, name, values) in enumerate(faces):
        s = mean_scores(bb, values, 50000 + 10 * j)
        if s is None:
            continue
        stim = "stim_%03d" % (len(rows) + 1)
        # The random faces' targets are labels only (the fit uses every rated emotion); round-robin over
        # the prototypes' emotions keeps the study's prototype-vs-borfeo design that load_ratings checks.
        target = (name.replace("prototype_", "").replace("_open", "") if cond == "prototype" else
                  EMOTIONS[j % len(EMOTIONS)])
        row = dict(stimulus=stim, image="stimuli/%s.png" % stim, condition=cond, target=target, variant=name,
                   machine_score=float(s[EMOTIONS.index(target)]))
        row.update({"score_%s" % e: float(v) for e, v in zip(EMOTIONS, s)})
        rows.append(row)
        r = panel.rate(panel.impressions(values, s), n_raters, rng)
        for k in range(n_raters):
            ratings += [("R%02d" % (k + 1), stim, cond, target, e, int(v)) for e, v in zip(EMOTIONS, r[k])]
    os.makedirs(os.path.join(out, "responses"), exist_ok=True)
    pd.DataFrame(rows).to_csv(os.path.join(out, "manifest.csv"), index=False)
    pd.DataFrame(ratings, columns=["participant", "stimulus", "condition", "target", "rated", "rating"]).to_csv(
        os.path.join(out, "responses", "ratings.csv"), index=False)
    scorer = dict(backend=bb.backend.name, version=str(getattr(bb.backend, "version", "")))
    with open(os.path.join(out, "export.yaml"), "w") as f:
        yaml.safe_dump(dict(note="simulated pilot study (benchmarks/human_model.py)",
                            runs=[dict(name="random_faces", scorer=scorer)]), f)
    return out, scorer, len(rows)


def optimize(bb, objective, seed, n_trials, n_initial):
    """One fear run; returns the values of the trial the run found best and its objective."""
    opt = common.make_borfeo(bb.space, seed=seed, n_initial=n_initial)
    best = (-np.inf, None)
    for t in range(n_trials):
        params, _ = opt.ask()
        values = bb.space.to_values([int(p) for p in params])
        s, found = bb.scores(values, seed=1000 * (seed + 1) + t)
        if not found:
            opt.mark_face_hidden(params)
            continue
        y = objective(s)
        opt.tell(params, y)
        if y > best[0]:
            best = (y, values)
    return best


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default="/tmp/bench/human_model")
    ap.add_argument("--faces", type=int, default=120, help="random faces in the pilot study (plus prototypes)")
    ap.add_argument("--raters", type=int, default=20, help="raters of the pilot study")
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--trials", type=int, default=40)
    ap.add_argument("--n-initial", type=int, default=10)
    ap.add_argument("--quick", action="store_true", help="40 faces, 2 seeds of 20 trials")
    args = ap.parse_args(argv)
    if args.quick:
        args.faces, args.seeds, args.trials = 40, 2, 20
    from borfeo_ros.analysis.studies import human_model_fit as F
    from borfeo_ros.run.human_model import load_human_model
    from borfeo_ros.run.objective import model_objective_value, objective_value

    t0 = time.time()
    bb = common.BlackBox()
    panel = Panel(bb)
    os.makedirs(args.out, exist_ok=True)
    export, scorer, n_stim = pilot_study(bb, panel, os.path.join(args.out, "pilot_study"), args.faces,
                                         args.raters, seed=0)
    model_path = os.path.join(args.out, "human_model.json")
    _, table, _ = F.run(export, model_path)
    model = load_human_model(model_path, backend=scorer["backend"], version=scorer["version"])
    print("pilot study: %d faces x %d raters (%.0f s); fit:" % (n_stim, args.raters, time.time() - t0))
    print(table[["emotion", "raw_r", "raw_heldout_r2", "model_heldout_r2", "verdict"]].to_string(index=False))

    objectives = {"raw score (objective:=target)": lambda s: objective_value(s, TARGET, "target"),
                  "human model (objective:=human_model)": lambda s: model_objective_value(s, TARGET, model)}
    rng = np.random.default_rng(123)
    results = []
    for label, fn in objectives.items():
        for seed in range(args.seeds):
            t1 = time.time()
            y, values = optimize(bb, fn, seed, args.trials, args.n_initial)
            s = mean_scores(bb, values, 90000 + seed)
            imp = panel.impressions(values, s)
            ratings = panel.rate(imp, 40, rng)[:, EMOTIONS.index(TARGET)]
            results.append(dict(objective=label, seed=seed, run_best=float(y),
                                scorer_fear=float(s[EMOTIONS.index(TARGET)]), brow_raise=panel.brow_raise(values),
                                panel_mean=float(panel.mean_rating(imp)[EMOTIONS.index(TARGET)]),
                                panel_40_raters=float(ratings.mean()),
                                predicted=model.predict(s, TARGET), seconds=time.time() - t1))
            print("%-38s seed %d: panel fear %.2f (40 raters %.2f), scorer fear %.3f, brows %.2f"
                  % (label, seed, results[-1]["panel_mean"], results[-1]["panel_40_raters"],
                     results[-1]["scorer_fear"], results[-1]["brow_raise"]))
    df = pd.DataFrame(results)
    summary = df.groupby("objective", sort=False).agg(
        runs=("seed", "size"), panel_fear_mean=("panel_mean", "mean"), panel_fear_sd=("panel_mean", "std"),
        panel_40_raters=("panel_40_raters", "mean"), scorer_fear=("scorer_fear", "mean"),
        brow_raise=("brow_raise", "mean"), model_predicted=("predicted", "mean")).reset_index()
    raw, hm = (df[df["objective"] == k]["panel_mean"].to_numpy() for k in objectives)
    from scipy import stats
    t = stats.ttest_ind(hm, raw, equal_var=False) if len(raw) > 1 else None
    print("\n" + summary.to_string(index=False))
    if t is not None:
        print("human model - raw score: %+.2f rating points (Welch t = %.2f, p = %.3g)"
              % (hm.mean() - raw.mean(), t.statistic, t.pvalue))
    df.to_csv(os.path.join(args.out, "runs.csv"), index=False)
    table.to_csv(os.path.join(args.out, "fit.csv"), index=False)
    info = dict(machine=common.machine(), seconds=time.time() - t0, args=vars(args), brow_weight=BROW_WEIGHT,
                summary=summary.to_dict(orient="records"),
                difference=float(hm.mean() - raw.mean()),
                welch_p=None if t is None else float(t.pvalue))
    with open(os.path.join(args.out, "summary.json"), "w") as f:
        json.dump(info, f, indent=1, default=str)
    plot(df, table, os.path.join(args.out, "human_model.png"))
    print("-> %s (%.0f s)" % (args.out, time.time() - t0))
    return 0


def plot(df, table, path):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    fig = Figure(figsize=(10, 3.8))
    ax = fig.add_subplot(121)
    x = np.arange(len(table))
    ax.bar(x - 0.2, table["raw_heldout_r2"].clip(lower=-0.2), 0.4, label="raw score, rescaled", color="#8c8c8c")
    ax.bar(x + 0.2, table["model_heldout_r2"].clip(lower=-0.2), 0.4, label="human model", color="#1f77b4")
    ax.set_xticks(x)
    ax.set_xticklabels(table["emotion"], rotation=30, fontsize=8)
    ax.set_ylabel("held-out R² of the mean rating")
    ax.set_title("Pilot study: predicting the panel", fontsize=10)
    ax.legend(fontsize=8, frameon=False)
    ax2 = fig.add_subplot(122)
    labels = list(dict.fromkeys(df["objective"]))
    for i, lab in enumerate(labels):
        v = df[df["objective"] == lab]["panel_mean"].to_numpy()
        ax2.scatter(np.full(len(v), i) + np.linspace(-0.08, 0.08, len(v)), v, color="black", s=14, zorder=3)
        ax2.bar(i, v.mean(), 0.5, color=["#8c8c8c", "#1f77b4"][i % 2])
    ax2.set_xticks(range(len(labels)))
    ax2.set_xticklabels([lab.split(" (")[0] for lab in labels], fontsize=9)
    ax2.set_ylabel("panel's mean fear rating (1-7)")
    ax2.set_ylim(1, 7)
    ax2.set_title("Best face of each fear run, rated by the panel", fontsize=10)
    fig.tight_layout()
    FigureCanvasAgg(fig)
    fig.savefig(path, dpi=110)


if __name__ == "__main__":
    sys.exit(main())
