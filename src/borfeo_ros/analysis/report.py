"""Run report: one self-contained HTML page per optimizer run (see docs/report.md).

    report <run_dir or folder of runs>... [--out DIR]

writes into DIR (default: ``<run>/report`` for one run, ``<common parent>/report``
for several)

* ``<run name>.html`` per run: a summary table; convergence (objective per
  trial and best so far, phases and failed trials marked); the seven scores
  of the prototype and the best dissimilar expressions with their images;
  what the model learned (the GP rebuilt from run.yaml + trials.jsonl, drawn
  with skopt's ``plot_objective`` partial dependence, axis names from the
  robot file);
* ``emotion_<emotion>.html`` for every emotion with two or more runs: median
  and interquartile range of best-so-far over the runs;
* ``index.html`` linking them all.

Every figure and image is embedded as a base64 data URI, so a page can be
copied, mailed and opened offline on its own; the only links are between
the pages of one report. No ROS here.
"""

import argparse
import base64
import datetime
import html
import io
import math
import os
import sys
import time
import warnings
from dataclasses import dataclass, field
from typing import Dict, List, Optional

import numpy as np
import yaml
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from borfeo_ros.emotions import EMOTIONS
from borfeo_ros.analysis.rating_plots import EMOTION_COLORS
from borfeo_ros.analysis.stimuli import StimulusExportError, discover_runs, load_run
from borfeo_ros.trial_record import (DEFAULT_MIN_DISTANCE, DEFAULT_TOP_K, finite_number, is_ok, prototype_trial,
                                     select_dissimilar)

# Partial dependence: a 12-dimension space has 66 pair panels of
# n_points^2 grid points, each averaging the GP over n_samples points.
DEFAULT_PD_POINTS = 12
DEFAULT_PD_SAMPLES = 60
GALLERY_WIDTH = 220            # px, embedded images are downscaled to this width
PHASE_STYLE = {                # colour, marker, label
    "seed": ("#ff7f0e", "*", "seed"),
    "initial": ("#7f7f7f", "o", "initial (space-filling)"),
    "model": ("#1f77b4", "o", "model (GP-UCB)"),
}
FAILED_STYLE = ("#d62728", "x")


class ReportError(ValueError):
    """A run folder cannot be reported on; the message names the file."""


# --------------------------------------------------------------------------
# Reading a run
# --------------------------------------------------------------------------

@dataclass
class RunData:
    path: str
    name: str
    emotion: str
    meta: dict
    trials: List[dict]
    best: Optional[dict]                 # best.yaml, None when absent
    notes: List[str] = field(default_factory=list)


def read_run(run_dir):
    """A run folder as :class:`RunData` (a half-written last trial line is dropped and noted)."""
    try:
        run = load_run(run_dir)
    except StimulusExportError as e:
        raise ReportError(str(e)) from None
    trials = sorted(run.trials, key=lambda t: int(t["index"]))
    notes = list(run.notes)
    best = None
    best_path = os.path.join(run_dir, "best.yaml")
    if os.path.isfile(best_path):
        try:
            with open(best_path) as f:
                best = yaml.safe_load(f)
        except yaml.YAMLError as e:
            notes.append("%s: invalid YAML (%s); ignored" % (best_path, e))
        if best is not None and not isinstance(best, dict):
            notes.append("%s: expected a mapping; ignored" % best_path)
            best = None
    return RunData(path=run.path, name=run.name, emotion=run.emotion, meta=run.meta, trials=trials,
                   best=best, notes=notes)


def best_so_far(trials):
    """(indices, objective or nan, best so far or nan), in index order."""
    idx = np.array([int(t["index"]) for t in trials], dtype=int)
    obj = np.array([float(t["objective"]) if is_ok(t) else np.nan for t in trials], dtype=float)
    best = np.full(len(obj), np.nan)
    cur = -np.inf
    for i, y in enumerate(obj):
        if np.isfinite(y) and y > cur:
            cur = y
        best[i] = cur if np.isfinite(cur) else np.nan
    return idx, obj, best


def top_trials(run, k=DEFAULT_TOP_K, min_distance=DEFAULT_MIN_DISTANCE):
    """The best dissimilar trials: best.yaml's top_k when present, else select_dissimilar."""
    by_index = {int(t["index"]): t for t in run.trials}
    if run.best and isinstance(run.best.get("top_k"), list) and run.best["top_k"]:
        out = []
        for entry in run.best["top_k"][:k]:
            t = by_index.get(int(entry.get("index", -1))) if isinstance(entry, dict) else None
            if t is None:
                run.notes.append("best.yaml: top_k trial %r is not in trials.jsonl"
                                 % (entry.get("index") if isinstance(entry, dict) else entry))
                continue
            out.append(t)
        if out:
            return out
    return select_dissimilar(run.trials, k, min_distance)


def best_trial(run):
    """best.yaml's best trial when it is in trials.jsonl, else the ok trial with the highest objective."""
    by_index = {int(t["index"]): t for t in run.trials}
    if run.best and "index" in run.best:
        try:
            t = by_index.get(int(run.best["index"]))
        except (TypeError, ValueError):
            t = None
        if t is not None:
            return t
    ok = [t for t in run.trials if is_ok(t)]
    return max(ok, key=lambda t: float(t["objective"])) if ok else None


def _parse_stamp(s):
    if not isinstance(s, str) or not s:
        return None
    try:
        return datetime.datetime.fromisoformat(s.replace("Z", "+00:00"))
    except ValueError:
        return None


def run_times(trials):
    """dict: wall (first to last trial stamp, s), busy (sum of per-trial timings, s), per-key means."""
    stamps = [d for d in (_parse_stamp(t.get("stamp")) for t in trials) if d is not None]
    wall = (max(stamps) - min(stamps)).total_seconds() if len(stamps) >= 2 else None
    busy, means, have = 0.0, {}, False
    for t in trials:
        tm = t.get("timings")
        if not isinstance(tm, dict):
            continue
        have = True
        if finite_number(tm.get("trial")):
            busy += float(tm["trial"]) + sum(float(tm[k]) for k in ("ask", "tell") if finite_number(tm.get(k)))
        else:
            busy += sum(float(v) for k, v in tm.items() if k != "tell_previous" and finite_number(v))
        for k, v in tm.items():
            if finite_number(v) and k != "tell_previous":
                means.setdefault(k, []).append(float(v))
    return dict(wall=wall, busy=busy if have else None,
                means={k: float(np.mean(v)) for k, v in means.items()})


def summary(run):
    """The summary table's fields of one run."""
    ok = [t for t in run.trials if is_ok(t)]
    best = best_trial(run)
    proto = prototype_trial(run.trials)
    if proto is None and run.best and isinstance(run.best.get("prototype"), dict):
        proto = {"index": run.best["prototype"].get("index"), "objective": run.best["prototype"].get("objective")}
    scorer = run.meta.get("scorer") or {}
    if not isinstance(scorer, dict):
        scorer = {"backend": str(scorer)}
    robot = run.meta.get("robot") or {}
    if not isinstance(robot, dict):
        robot = {"name": str(robot)}
    times = run_times(run.trials)
    phases = {}
    for t in run.trials:
        phases[t.get("phase", "?")] = phases.get(t.get("phase", "?"), 0) + 1
    return dict(
        run=run.name, emotion=run.emotion, trials=len(run.trials), failed=len(run.trials) - len(ok),
        phases=phases, n_trials_planned=run.meta.get("n_trials"),
        best_objective=float(best["objective"]) if best is not None else None,
        best_index=int(best["index"]) if best is not None else None,
        prototype_objective=(float(proto["objective"]) if proto is not None and finite_number(proto.get("objective"))
                             else None),
        prototype_index=proto.get("index") if proto is not None else None,
        wall_time=times["wall"], busy_time=times["busy"], timing_means=times["means"],
        scorer=scorer.get("backend"), scorer_version=scorer.get("version"),
        robot=robot.get("name"), robot_sha256=robot.get("sha256"),
        space=run.meta.get("space"), antagonists=run.meta.get("antagonists"),
        objective=run.meta.get("objective", "target"), seed=run.meta.get("seed"),
        n_initial=run.meta.get("n_initial"), kappa=run.meta.get("kappa"))


# --------------------------------------------------------------------------
# Figures (Agg canvas; PNG bytes)
# --------------------------------------------------------------------------

def figure_png(fig, dpi=100):
    FigureCanvasAgg(fig)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    return buf.getvalue()


def data_uri(png, mime="image/png"):
    return "data:%s;base64,%s" % (mime, base64.b64encode(png).decode("ascii"))


def plot_convergence(run, ax=None):
    """Objective per trial (by phase), failed trials, best so far. Returns the Figure."""
    fig = None
    if ax is None:
        fig = Figure(figsize=(9.0, 3.6))
        ax = fig.add_subplot(111)
    trials = run.trials
    if not trials:
        ax.text(0.5, 0.5, "no trials", ha="center", va="center", transform=ax.transAxes)
        return fig or ax.figure
    idx, obj, best = best_so_far(trials)
    finite = obj[np.isfinite(obj)]
    lo = float(finite.min()) if finite.size else 0.0
    hi = float(finite.max()) if finite.size else 1.0
    pad = 0.06 * (hi - lo if hi > lo else 1.0)
    phases = np.array([t.get("phase", "model") for t in trials])
    model_idx = idx[phases == "model"]
    if model_idx.size:
        ax.axvspan(model_idx.min() - 0.5, idx.max() + 0.5, color="#1f77b4", alpha=0.06, lw=0)
        ax.axvline(model_idx.min() - 0.5, color="#1f77b4", lw=0.8, ls=":")
    for phase, (color, marker, label) in PHASE_STYLE.items():
        m = (phases == phase) & np.isfinite(obj)
        if m.any():
            ax.scatter(idx[m], obj[m], c=color, marker=marker, s=60 if marker == "*" else 22,
                       edgecolors="black", linewidths=0.4, label=label, zorder=3)
    other = ~np.isin(phases, list(PHASE_STYLE)) & np.isfinite(obj)
    if other.any():
        ax.scatter(idx[other], obj[other], c="#2ca02c", s=22, label="other phase", zorder=3)
    failed = ~np.isfinite(obj)
    if failed.any():
        ax.scatter(idx[failed], np.full(failed.sum(), lo - pad), c=FAILED_STYLE[0], marker=FAILED_STYLE[1],
                   s=30, label="failed (%d)" % failed.sum(), zorder=3, clip_on=False)
    if np.isfinite(best).any():
        ax.step(idx, best, where="post", color="black", lw=1.4, label="best so far", zorder=2)
    proto = prototype_trial(trials)
    if proto is not None and is_ok(proto):
        ax.axhline(float(proto["objective"]), color=PHASE_STYLE["seed"][0], lw=0.9, ls="--",
                   label="prototype (trial %d)" % int(proto["index"]))
    ax.set_ylim(lo - 2 * pad, hi + pad)
    ax.set_xlim(idx.min() - 0.8, idx.max() + 0.8)
    ax.set_xlabel("trial")
    ax.set_ylabel("objective (%s of %s)" % (run.meta.get("objective", "target"), run.emotion))
    ax.set_title("%s: convergence" % run.name, fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, frameon=False, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    if fig is not None:
        fig.tight_layout()
    return fig or ax.figure


def aggregate_best_so_far(runs):
    """(trial number 0..n-1, matrix runs x trials of best so far, nan past a run's end)."""
    curves = [best_so_far(r.trials)[2] for r in runs]
    n = max((len(c) for c in curves), default=0)
    m = np.full((len(curves), n), np.nan)
    for i, c in enumerate(curves):
        m[i, :len(c)] = c
    return np.arange(n), m


def plot_aggregate(runs, emotion):
    """Median and interquartile range of best so far over several runs of one emotion."""
    fig = Figure(figsize=(7.5, 3.6))
    ax = fig.add_subplot(111)
    x, m = aggregate_best_so_far(runs)
    for r, row in zip(runs, m):
        ax.plot(x, row, color="#9ecae1", lw=0.8, zorder=1)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)     # all-nan columns
        med = np.nanmedian(m, axis=0)
        q1, q3 = np.nanpercentile(m, 25, axis=0), np.nanpercentile(m, 75, axis=0)
    ok = np.isfinite(med)
    ax.fill_between(x[ok], q1[ok], q3[ok], color="#1f77b4", alpha=0.25, lw=0, label="interquartile range")
    ax.plot(x[ok], med[ok], color="#08306b", lw=2, label="median of %d runs" % len(runs))
    ax.plot([], [], color="#9ecae1", lw=0.8, label="single runs")
    ax.set_xlabel("trial")
    ax.set_ylabel("best objective so far")
    ax.set_title("%s: best so far over %d runs" % (emotion, len(runs)), fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, frameon=False, loc="lower right")
    fig.tight_layout()
    return fig


def score_entries(run, k=DEFAULT_TOP_K, min_distance=DEFAULT_MIN_DISTANCE):
    """[(label, trial)]: the prototype seed trial (if any) then the best dissimilar trials."""
    entries = []
    proto = prototype_trial(run.trials)
    if proto is not None:
        entries.append(("prototype (trial %d)" % int(proto["index"]), proto))
    for rank, t in enumerate(top_trials(run, k, min_distance), 1):
        entries.append(("#%d trial %d" % (rank, int(t["index"])), t))
    return entries


def plot_scores(entries, emotion):
    """Stacked horizontal bars of the seven scores of each entry; the target emotion is outlined."""
    fig = Figure(figsize=(7.5, 0.45 * max(len(entries), 1) + 1.5))
    ax = fig.add_subplot(111)
    if not entries:
        ax.text(0.5, 0.5, "no successful trials", ha="center", va="center", transform=ax.transAxes)
        return fig
    y = np.arange(len(entries))[::-1]
    left = np.zeros(len(entries))
    for e, color in zip(EMOTIONS, EMOTION_COLORS):
        vals = np.array([float((t.get("scores") or {}).get(e) or 0.0) for _, t in entries])
        ax.barh(y, vals, left=left, color=color, label=e, height=0.7,
                edgecolor="black" if e == emotion else "white", linewidth=1.4 if e == emotion else 0.3)
        for yi, l, v in zip(y, left, vals):
            if v >= 0.08:
                ax.text(l + v / 2, yi, "%.2f" % v, ha="center", va="center", fontsize=7, color="white")
        left += vals
    ax.set_yticks(y)
    ax.set_yticklabels([lab for lab, _ in entries], fontsize=8)
    ax.set_xlim(0, max(1.0, float(left.max())))
    ax.set_xlabel("score (target emotion outlined: %s)" % emotion)
    ax.legend(fontsize=7, frameon=False, ncol=7, loc="upper center", bbox_to_anchor=(0.5, -0.28))
    ax.set_title("the seven scores of the prototype and the best dissimilar expressions", fontsize=10)
    fig.tight_layout()
    return fig


# --------------------------------------------------------------------------
# The model: rebuilt GP, partial dependence
# --------------------------------------------------------------------------

def resolve_robot_file(meta, run_dir, override=None):
    """(path or None, note or None): the run's robot file, else config/<robot name>.yaml."""
    if override:
        return (override, None) if os.path.isfile(override) else (None, "robot file %s not found" % override)
    robot = meta.get("robot") or {}
    if not isinstance(robot, dict):
        robot = {"name": str(robot)}
    try:
        from borfeo_ros.robot import package_dir
        pkg = package_dir()
    except RuntimeError:
        pkg = None
    f = robot.get("file")
    by_file = []
    if f:
        f = os.path.expanduser(str(f))
        by_file = [f] if os.path.isabs(f) else (
            [os.path.join(run_dir, f), os.path.abspath(f)] + ([os.path.join(pkg, f)] if pkg else []))
    for c in by_file:
        if os.path.isfile(c):
            return c, None
    name = robot.get("name")
    if name and pkg:
        c = os.path.join(pkg, "config", "%s.yaml" % name)
        if os.path.isfile(c):
            return c, ("robot file %s not found; used %s (by robot name)" % (f, c)) if f else None
    return None, ("no robot file: run.yaml names %s, not found (pass --robot)"
                  % (f or ("robot %r" % name if name else "no robot")))


def rebuild_optimizer(run, robot_file=None):
    """(ExpressionOptimizer fitted to the run's ok trials, space, notes).

    Uses the run's space, antagonist encoding, kappa and seed. ``n_initial``
    is set to 0 so the GP is fitted however few trials there are (the model
    does not depend on it; only the choice of the next point does) and the
    acquisition is optimized by sampling (its next point is not needed).
    Raises ReportError with a readable reason when it cannot be rebuilt.
    """
    from borfeo_ros.optimizer import ExpressionOptimizer
    from borfeo_ros.robot import RobotFileError, load_robot
    from borfeo_ros.space import ParameterSpace

    notes = []
    path, note = resolve_robot_file(run.meta, run.path, robot_file)
    if note:
        notes.append(note)
    if path is None:
        raise ReportError(note)
    try:
        robot = load_robot(path)
    except RobotFileError as e:
        raise ReportError(str(e)) from None
    want = (run.meta.get("robot") or {}).get("sha256") if isinstance(run.meta.get("robot"), dict) else None
    if want and robot.sha256 != want:
        notes.append("robot file %s differs from the run's (sha256 %s..., run %s...): axis names and bounds "
                     "may not match" % (path, robot.sha256[:10], str(want)[:10]))
    try:
        space = ParameterSpace(robot, run.meta.get("space", "symmetric"), run.meta.get("antagonists", "signed"))
    except ValueError as e:
        raise ReportError("parameter space: %s" % e) from None
    xs, ys = [], []
    for t in run.trials:
        if not is_ok(t):
            continue
        p = t.get("params")
        if p is None and t.get("values") is not None:
            p = space.from_values(t["values"])
        if p is None or len(p) != space.n_dims:
            raise ReportError("trial %s: params %r do not fit the %d-dimension space %r"
                              % (t["index"], p, space.n_dims, space.name))
        xs.append([int(round(float(v))) for v in p])
        ys.append(float(t["objective"]))
    if len(xs) < 2:
        raise ReportError("fewer than 2 successful trials: nothing to model")
    kappa = run.meta.get("kappa", 1.96)
    seed = run.meta.get("seed", 0)
    opt = ExpressionOptimizer(space, n_initial=0, kappa=float(kappa) if finite_number(kappa) else 1.96,
                              initial_point_generator="random", seed=int(seed) if finite_number(seed) else 0,
                              acq_optimizer="sampling")
    try:
        opt.tell_many(xs, ys)
    except ValueError as e:
        raise ReportError("the optimizer refused the trials: %s" % e) from None
    return opt, space, notes


class _NegatedModel:
    """skopt minimizes -objective; the plots show the objective itself."""

    def __init__(self, model):
        self.model = model

    def predict(self, X, **kwargs):
        return -np.asarray(self.model.predict(X, **kwargs))


def _dimension_label(d):
    if d.signed and " | " in d.label:
        pos, neg = d.label.split(" | ", 1)
        return "+%s\n\u2212%s" % (pos, neg)
    return d.label


def plot_partial_dependence(opt, space, n_points=DEFAULT_PD_POINTS, n_samples=DEFAULT_PD_SAMPLES, seed=0,
                            size=1.45):
    """skopt.plots.plot_objective of the rebuilt GP, in objective units (higher is better)."""
    import matplotlib
    if "matplotlib.pyplot" not in sys.modules:
        matplotlib.use("Agg")        # skopt.plots imports pyplot; never open a window
    from skopt.plots import plot_objective

    res = opt.result()
    if res is None or not res.models:
        raise ReportError("the optimizer has no fitted model")
    res = type(res)(dict(res))
    res.models = [_NegatedModel(res.models[-1])]
    labels = [_dimension_label(d) for d in space.dimensions]
    n = len(labels)
    fig = Figure(figsize=(size * n + 0.8, size * n + 0.6))
    ax = fig.add_subplot(111)
    state = np.random.get_state()            # space.rvs draws from the global RNG
    np.random.seed(seed)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            plot_objective(res, n_points=n_points, n_samples=n_samples, dimensions=labels, ax=ax,
                           cmap="viridis", levels=8)
    finally:
        np.random.set_state(state)
    for a in fig.axes:
        a.tick_params(labelsize=6)
        a.xaxis.label.set_fontsize(7)
        a.yaxis.label.set_fontsize(7)
    fig.suptitle("partial dependence of the GP's predicted objective (higher is better); "
                 "black dots: trials, red star: best trial", fontsize=9)
    fig.subplots_adjust(left=0.09, bottom=0.09, right=0.95, top=0.96)
    return fig


def model_description(opt):
    """The GP's fitted kernel (length scales per dimension) as text."""
    res = opt.result()
    try:
        return str(res.models[-1].kernel_)
    except (AttributeError, IndexError, TypeError):
        return ""


# --------------------------------------------------------------------------
# HTML
# --------------------------------------------------------------------------

CSS = """
body { font-family: sans-serif; max-width: 1250px; margin: 1em auto; padding: 0 1em; color: #222; }
h1 { font-size: 1.5em; } h2 { font-size: 1.2em; border-bottom: 1px solid #ccc; margin-top: 1.6em; }
table { border-collapse: collapse; margin: 0.5em 0; font-size: 0.9em; }
td, th { border: 1px solid #ccc; padding: 3px 8px; text-align: left; vertical-align: top; }
th { background: #f2f2f2; }
td.num { text-align: right; font-family: monospace; }
img.fig { max-width: 100%; }
.gallery { display: flex; flex-wrap: wrap; gap: 12px; }
.gallery figure { margin: 0; padding: 6px; border: 1px solid #ddd; background: #fafafa; }
.gallery figure.proto { border-color: #ff7f0e; }
.gallery figcaption { font-size: 0.8em; max-width: WIDTHpx; }
.note { color: #8a4b00; font-size: 0.9em; }
.missing { width: WIDTHpx; height: 120px; display: flex; align-items: center; justify-content: center;
           background: #eee; color: #888; }
pre { font-size: 0.75em; white-space: pre-wrap; background: #f7f7f7; padding: 6px; }
""".replace("WIDTH", str(GALLERY_WIDTH))


def _e(x):
    return html.escape("" if x is None else str(x))


def _fmt(v, digits=3):
    if v is None:
        return "\u2013"
    if isinstance(v, float):
        return ("%%.%df" % digits) % v if math.isfinite(v) else "\u2013"
    return str(v)


def _duration(s):
    if s is None:
        return "\u2013"
    s = float(s)
    if s < 120:
        return "%.1f s" % s
    if s < 7200:
        return "%.1f min" % (s / 60)
    return "%.2f h" % (s / 3600)


def _page(title, body):
    return ("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>%s</title>\n"
            "<style>%s</style>\n</head>\n<body>\n%s\n<p class=\"note\">generated by borfeo report, %s</p>\n"
            "</body>\n</html>\n" % (_e(title), CSS, body,
                                    datetime.datetime.now().strftime("%Y-%m-%d %H:%M")))


def _table(rows, header=None):
    out = ["<table>"]
    if header:
        out.append("<tr>%s</tr>" % "".join("<th>%s</th>" % _e(h) for h in header))
    for row in rows:
        cells = []
        for c in row:
            if isinstance(c, tuple):          # (html, css class): already escaped
                cells.append("<td class=\"%s\">%s</td>" % (c[1], c[0]))
            else:
                cells.append("<td>%s</td>" % _e(c))
        out.append("<tr>%s</tr>" % "".join(cells))
    out.append("</table>")
    return "\n".join(out)


def _img_tag(png, alt, cls="fig"):
    return "<img class=\"%s\" alt=\"%s\" src=\"%s\">" % (cls, _e(alt), data_uri(png))


def _thumbnail(path, width=GALLERY_WIDTH):
    """PNG bytes of an image downscaled to ``width``; None when unreadable."""
    import cv2
    img = cv2.imread(path, cv2.IMREAD_COLOR)
    if img is None:
        return None
    h, w = img.shape[:2]
    if w > width:
        img = cv2.resize(img, (width, max(1, int(round(h * width / float(w))))), interpolation=cv2.INTER_AREA)
    ok, buf = cv2.imencode(".png", img)
    return buf.tobytes() if ok else None


def _gallery(run, entries):
    items = []
    for label, t in entries:
        cls = "proto" if label.startswith("prototype") else ""
        img = t.get("image")
        png = _thumbnail(os.path.join(run.path, img)) if img else None
        if img and png is None:
            run.notes.append("trial %s: image %s missing or unreadable" % (t["index"], img))
        pic = _img_tag(png, label, cls="thumb") if png else "<div class=\"missing\">no image</div>"
        cap = "%s<br>objective %s%s" % (_e(label), _fmt(float(t["objective"])) if is_ok(t) else "\u2013",
                                        " (seed %s)" % _e(t.get("seed")) if t.get("phase") == "seed" else "")
        items.append("<figure class=\"%s\">%s<figcaption>%s</figcaption></figure>" % (cls, pic, cap))
    return "<div class=\"gallery\">%s</div>" % "\n".join(items)


def _summary_rows(s):
    phases = ", ".join("%s %d" % (p, n) for p, n in sorted(s["phases"].items()))
    best = "%s (trial %s)" % (_fmt(s["best_objective"]), s["best_index"]) if s["best_index"] is not None else "\u2013"
    proto = ("%s (trial %s)" % (_fmt(s["prototype_objective"]), s["prototype_index"])
             if s["prototype_index"] is not None else "none (no prototype seed trial)")
    scorer = " ".join(str(x) for x in (s["scorer"], s["scorer_version"]) if x) or "\u2013"
    robot = "%s%s" % (s["robot"] or "\u2013", " (sha256 %s\u2026)" % str(s["robot_sha256"])[:12]
                      if s["robot_sha256"] else "")
    planned = " of %s planned" % s["n_trials_planned"] if s["n_trials_planned"] else ""
    return [
        ("emotion", s["emotion"]),
        ("trials", "%d%s (%s)" % (s["trials"], planned, phases)),
        ("failed", s["failed"]),
        ("best objective", best),
        ("prototype's objective", proto),
        ("total time", "%s wall clock (first to last trial); %s in trials (move, settle, score, ask, tell)"
         % (_duration(s["wall_time"]), _duration(s["busy_time"]))),
        ("scorer", scorer),
        ("objective", s["objective"]),
        ("robot", robot),
        ("space", "%s, antagonists %s" % (s["space"] or "\u2013", s["antagonists"] or "\u2013")),
        ("optimizer", "GP-UCB (skopt LCB), kappa %s, %s initial points, seed %s"
         % (s["kappa"], s["n_initial"], s["seed"])),
    ]


def run_page(run, robot_file=None, k=DEFAULT_TOP_K, min_distance=DEFAULT_MIN_DISTANCE,
             n_points=DEFAULT_PD_POINTS, n_samples=DEFAULT_PD_SAMPLES, with_model=True, links=()):
    """The HTML of one run's report page."""
    s = summary(run)
    body = ["<h1>borfeo run %s</h1>" % _e(run.name)]
    if links:
        body.append("<p>%s</p>" % " | ".join("<a href=\"%s\">%s</a>" % (_e(h), _e(t)) for h, t in links))
    body.append("<p>%s</p>" % _e(os.path.abspath(run.path)))
    body.append("<h2>Summary</h2>")
    body.append(_table(_summary_rows(s)))
    if s["timing_means"]:
        keys = [k_ for k_ in ("move", "settle", "score", "ask", "tell", "log", "trial") if k_ in s["timing_means"]]
        body.append("<p>mean per trial: %s</p>" % _e(", ".join("%s %.2f s" % (k_, s["timing_means"][k_])
                                                              for k_ in keys)))

    body.append("<h2>Convergence</h2>")
    body.append(_img_tag(figure_png(plot_convergence(run)), "convergence"))
    body.append("<p>Each dot is one trial's objective, coloured by phase: seed (warm start, e.g. the "
                "prototype), initial (space-filling, before the GP is used) and model (proposed by GP-UCB; "
                "shaded). Red crosses at the bottom are failed trials: a pose that hid the face (told to the "
                "model as the worst value so far) or a scorer or camera fault (not told). The black step "
                "line is the best objective so far.</p>")

    entries = score_entries(run, k, min_distance)
    body.append("<h2>Best expressions</h2>")
    body.append(_img_tag(figure_png(plot_scores(entries, run.emotion)), "scores of the best expressions"))
    rows = [[lab] + [(_e(_fmt(float((t.get("scores") or {}).get(e) or 0.0))), "num") for e in EMOTIONS]
            for lab, t in entries]
    body.append(_table(rows, header=["expression"] + list(EMOTIONS)))
    body.append("<p>The best %d expressions whose 35 actuator values are at least %g apart (%s), next to the "
                "prototype (the seed trial labelled prototype; none if the run had no such seed).</p>"
                % (k, min_distance, "from best.yaml" if run.best and run.best.get("top_k") else
                   "chosen with select_dissimilar"))
    body.append(_gallery(run, entries))

    body.append("<h2>What the model learned</h2>")
    if with_model:
        t0 = time.monotonic()
        try:
            opt, space, notes = rebuild_optimizer(run, robot_file)
            run.notes.extend(notes)
            fig = plot_partial_dependence(opt, space, n_points=n_points, n_samples=n_samples)
            body.append(_img_tag(figure_png(fig, dpi=72), "partial dependence"))
            body.append("<p>The GP was refitted to the %d successful trials (space %s, %d dimensions; "
                        "%.1f s). Diagonal: the predicted objective as one dimension varies, averaged over "
                        "%d random settings of the others (red dashed line: the best trial). Below the "
                        "diagonal: the same for pairs of dimensions (yellow is better). Signed dimensions "
                        "drive the first axis when positive and its antagonist (\u2212) when negative. "
                        "This is the model's estimate, reliable only where trials are dense.</p>"
                        % (opt.n_told, space.name, space.n_dims, time.monotonic() - t0, n_samples))
            kernel = model_description(opt)
            if kernel:
                dims = ", ".join("%d: %s" % (i, d.name) for i, d in enumerate(space.dimensions))
                body.append("<p>Fitted kernel (length scales in the order %s; inputs scaled to 0..1):</p>"
                            "<pre>%s</pre>" % (_e(dims), _e(kernel)))
        except Exception as e:           # the model section must never take the report down
            body.append("<p class=\"note\">The model could not be rebuilt: %s</p>" % _e(e))
            run.notes.append("model: %s" % e)
    else:
        body.append("<p class=\"note\">skipped (--no-model)</p>")

    if run.notes:
        body.append("<h2>Notes</h2><ul>%s</ul>" % "".join("<li class=\"note\">%s</li>" % _e(n) for n in run.notes))
    return _page("borfeo run %s" % run.name, "\n".join(body))


def emotion_page(emotion, runs, run_pages):
    """Several runs of one emotion: median and IQR of best so far, a table of the runs."""
    body = ["<h1>borfeo: %d runs of %s</h1>" % (len(runs), _e(emotion)),
            "<p><a href=\"index.html\">all runs</a></p>",
            _img_tag(figure_png(plot_aggregate(runs, emotion)), "best so far, median and IQR"),
            "<p>Best objective so far after each trial: median over the runs (dark line) and interquartile "
            "range (band); thin lines are the single runs. A run that stopped early counts only up to its "
            "last trial.</p>"]
    rows = []
    for r in runs:
        s = summary(r)
        rows.append([("<a href=\"%s\">%s</a>" % (_e(run_pages[r.path]), _e(r.name)), ""), s["trials"], s["failed"],
                     (_e(_fmt(s["best_objective"])), "num"), s["best_index"],
                     (_e(_fmt(s["prototype_objective"])), "num"), s["scorer"], s["seed"]])
    body.append(_table(rows, header=["run", "trials", "failed", "best", "best trial", "prototype", "scorer",
                                     "seed"]))
    _, m = aggregate_best_so_far(runs)
    finals = [row[np.isfinite(row)][-1] for row in m if np.isfinite(row).any()]
    if finals:
        body.append("<p>final best: median %.3f, interquartile range %.3f\u2013%.3f, n = %d</p>"
                    % (np.median(finals), np.percentile(finals, 25), np.percentile(finals, 75), len(finals)))
    return _page("borfeo %s runs" % emotion, "\n".join(body))


def index_page(runs, run_pages, emotion_pages, errors):
    body = ["<h1>borfeo run reports</h1>"]
    if emotion_pages:
        body.append("<p>per emotion: %s</p>" % " | ".join(
            "<a href=\"%s\">%s</a>" % (_e(p), _e(e)) for e, p in emotion_pages.items()))
    rows = []
    for r in runs:
        s = summary(r)
        rows.append([("<a href=\"%s\">%s</a>" % (_e(run_pages[r.path]), _e(r.name)), ""), s["emotion"],
                     s["trials"], s["failed"], (_e(_fmt(s["best_objective"])), "num"), s["best_index"],
                     (_e(_fmt(s["prototype_objective"])), "num"), _duration(s["wall_time"]),
                     " ".join(str(x) for x in (s["scorer"], s["scorer_version"]) if x)])
    body.append(_table(rows, header=["run", "emotion", "trials", "failed", "best", "best trial", "prototype",
                                     "time", "scorer"]))
    if errors:
        body.append("<h2>Runs not reported</h2><ul>%s</ul>" % "".join("<li class=\"note\">%s</li>" % _e(e)
                                                                      for e in errors))
    return _page("borfeo run reports", "\n".join(body))


# --------------------------------------------------------------------------
# Writing a report
# --------------------------------------------------------------------------

@dataclass
class ReportResult:
    out_dir: str
    index: str
    run_pages: Dict[str, str]         # run dir -> page path
    emotion_pages: Dict[str, str]     # emotion -> page path
    notes: Dict[str, List[str]]       # run name -> notes
    errors: List[str]


def default_out_dir(run_dirs):
    if len(run_dirs) == 1:
        return os.path.join(run_dirs[0], "report")
    parent = os.path.commonpath([os.path.abspath(os.path.dirname(os.path.normpath(p))) for p in run_dirs])
    return os.path.join(parent, "report")


def _page_name(name, used):
    base = "".join(c if c.isalnum() or c in "-_." else "_" for c in name) or "run"
    out, k = base, 1
    while out + ".html" in used:
        k += 1
        out = "%s_%d" % (base, k)
    used.add(out + ".html")
    return out + ".html"


def write_report(paths, out_dir=None, robot_file=None, k=DEFAULT_TOP_K, min_distance=DEFAULT_MIN_DISTANCE,
                 n_points=DEFAULT_PD_POINTS, n_samples=DEFAULT_PD_SAMPLES, with_model=True):
    """Report on the runs among ``paths`` (run folders or folders of runs); returns a ReportResult.

    A run that cannot be read is listed in ``errors`` (and on the index
    page); the others are still reported.
    """
    try:
        run_dirs = discover_runs(paths)
    except StimulusExportError as e:
        raise ReportError(str(e)) from None
    if not run_dirs:
        raise ReportError("no runs in %s" % ", ".join(paths))
    out_dir = out_dir or default_out_dir(run_dirs)
    os.makedirs(out_dir, exist_ok=True)
    runs, errors = [], []
    for d in run_dirs:
        try:
            runs.append(read_run(d))
        except ReportError as e:
            errors.append("%s: %s" % (d, e))
    used = {"index.html"}
    run_pages = {r.path: _page_name(r.name, used) for r in runs}
    by_emotion = {}
    for r in runs:
        by_emotion.setdefault(r.emotion, []).append(r)
    emotion_pages = {e: _page_name("emotion_" + e, used) for e in EMOTIONS if len(by_emotion.get(e, ())) >= 2}
    for r in runs:
        links = [("index.html", "all runs")]
        if r.emotion in emotion_pages:
            links.append((emotion_pages[r.emotion], "all %s runs" % r.emotion))
        text = run_page(r, robot_file=robot_file, k=k, min_distance=min_distance, n_points=n_points,
                        n_samples=n_samples, with_model=with_model, links=links)
        with open(os.path.join(out_dir, run_pages[r.path]), "w", encoding="utf-8") as f:
            f.write(text)
    for e, page in emotion_pages.items():
        with open(os.path.join(out_dir, page), "w", encoding="utf-8") as f:
            f.write(emotion_page(e, by_emotion[e], run_pages))
    index = os.path.join(out_dir, "index.html")
    with open(index, "w", encoding="utf-8") as f:
        f.write(index_page(runs, run_pages, emotion_pages, errors))
    return ReportResult(out_dir=out_dir, index=index,
                        run_pages={p: os.path.join(out_dir, n) for p, n in run_pages.items()},
                        emotion_pages={e: os.path.join(out_dir, n) for e, n in emotion_pages.items()},
                        notes={r.name: list(r.notes) for r in runs}, errors=errors)


def build_parser():
    p = argparse.ArgumentParser(
        prog="report",
        description="Self-contained HTML report of borfeo optimizer runs: convergence, the best expressions "
                    "and their scores, the GP's partial dependence, a summary; per emotion with several runs, "
                    "the median and IQR of best-so-far.")
    p.add_argument("runs", nargs="+", help="run folders (runs/<emotion>_<stamp>) or folders of runs")
    p.add_argument("-o", "--out", help="output folder (default: <run>/report for one run, "
                                       "<common parent>/report for several)")
    p.add_argument("--robot", help="robot file to rebuild the model with (default: the one run.yaml names, "
                                   "else config/<robot name>.yaml)")
    p.add_argument("-k", type=int, default=DEFAULT_TOP_K, help="best dissimilar expressions shown "
                                                               "(default %d)" % DEFAULT_TOP_K)
    p.add_argument("--min-distance", type=float, default=DEFAULT_MIN_DISTANCE,
                   help="their minimum actuator distance when best.yaml has no top_k (default %g)"
                        % DEFAULT_MIN_DISTANCE)
    p.add_argument("--pd-points", type=int, default=DEFAULT_PD_POINTS,
                   help="partial dependence grid points per dimension (default %d)" % DEFAULT_PD_POINTS)
    p.add_argument("--pd-samples", type=int, default=DEFAULT_PD_SAMPLES,
                   help="random samples averaged per grid point (default %d)" % DEFAULT_PD_SAMPLES)
    p.add_argument("--no-model", action="store_true", help="skip rebuilding the GP (faster)")
    return p


def main(argv=None):
    """``report`` command line; returns the exit status (2: a run could not be read)."""
    args = build_parser().parse_args(argv)
    try:
        res = write_report(args.runs, args.out, robot_file=args.robot, k=args.k, min_distance=args.min_distance,
                           n_points=args.pd_points, n_samples=args.pd_samples, with_model=not args.no_model)
    except ReportError as e:
        print("error: %s" % e, file=sys.stderr)
        return 2
    for name, notes in res.notes.items():
        for n in notes:
            print("note: %s: %s" % (name, n), file=sys.stderr)
    for e in res.errors:
        print("error: %s" % e, file=sys.stderr)
    print("%d run page(s), %d emotion page(s) -> %s" % (len(res.run_pages), len(res.emotion_pages), res.index))
    return 2 if res.errors else 0
