"""The report's figures (Agg canvas; PNG bytes): convergence, best so far over runs, the scores."""

import base64
import io
import warnings

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from borfeo_ros.analysis.palette import EMOTION_COLORS
from borfeo_ros.analysis.reports.report_run import (
    acquisition_name,
    best_so_far,
    confirmed_best,
    counted,
    observed_best,
    top_trials,
)
from borfeo_ros.emotions import EMOTIONS
from borfeo_ros.run.trial_record import DEFAULT_MIN_DISTANCE, DEFAULT_TOP_K, is_ok, prototype_trial

PHASE_STYLE = {                # colour, marker, label
    "seed": ("#ff7f0e", "*", "seed"),
    "initial": ("#7f7f7f", "o", "initial (space-filling)"),
    "model": ("#1f77b4", "o", "model (%s)"),     # the run's acquisition
    "confirm": ("#9467bd", "D", "confirm (re-filmed best candidates)"),
}
FAILED_STYLE = ("#d62728", "x")
CONFIRMED_COLOR = "#006d2c"



# --------------------------------------------------------------------------
# Figures (Agg canvas; PNG bytes)
# --------------------------------------------------------------------------

def figure_png(fig, dpi=100):
    """A matplotlib figure as PNG bytes."""
    FigureCanvasAgg(fig)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    return buf.getvalue()


def data_uri(png, mime="image/png"):
    """An image inlined as a data: URI (the pages are self-contained)."""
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
            if phase == "model":
                label = label % acquisition_name(run.meta)
            ax.scatter(idx[m], obj[m], c=color, marker=marker, s=60 if marker == "*" else 22,
                       edgecolors="black", linewidths=0.4, label=label, zorder=3)
    other = ~np.isin(phases, list(PHASE_STYLE)) & np.isfinite(obj)
    if other.any():
        ax.scatter(idx[other], obj[other], c="#2ca02c", s=22, label="other phase", zorder=3)
    failed = ~np.isfinite(obj)
    if failed.any():
        ax.scatter(idx[failed], np.full(failed.sum(), lo - pad), c=FAILED_STYLE[0], marker=FAILED_STYLE[1],
                   s=30, label="failed (%d)" % failed.sum(), zorder=3, clip_on=False)
    confirmed = confirmed_best(run)
    if np.isfinite(best).any():
        peak = observed_best(trials)
        label = ("best observed so far (peak %.3f, trial %d)" % (float(peak["objective"]), int(peak["index"]))
                 if confirmed else "best so far")
        ax.step(idx, best, where="post", color="black", lw=1.4, label=label, zorder=2)
    if confirmed:
        # best.yaml's best: the summary's value, below the observed peak when that was a lucky frame
        value, index, rule = confirmed
        ax.axhline(value, color=CONFIRMED_COLOR, lw=1.2, ls="-.", zorder=2,
                   label="confirmed best %.3f (trial %d: mean of %s)"
                         % (value, index, counted(int(rule.get("refilmed_trials", 0)), "re-filmed trial")))
        ax.scatter([index], [value], marker="P", s=90, c=CONFIRMED_COLOR, edgecolors="black", linewidths=0.5,
                   zorder=4)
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
    for _r, row in zip(runs, m):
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


def rated_trials(run):
    """The trials people rated (objective human or blend): [(trial, mean, sd, n, machine)] for the run's emotion."""
    out = []
    for t in run.trials:
        summary = ((t.get("human") or {}).get("summary") or {}).get(run.emotion)
        if summary:
            machine = ((t.get("machine") or {}).get("scores") or {}).get(run.emotion)
            out.append((t, summary["mean"], summary["sd"], summary["n"], machine))
    return out


def plot_ratings(rated, emotion):
    """Per trial the mean rating and its spread; beside it, the machine's score against people's."""
    fig = Figure(figsize=(10, 3.6))
    FigureCanvasAgg(fig)
    ax, bx = fig.add_subplot(1, 2, 1), fig.add_subplot(1, 2, 2)
    color = EMOTION_COLORS[EMOTIONS.index(emotion)]
    idx = [t["index"] for t, _, _, _, _ in rated]
    ax.errorbar(idx, [m for _, m, _, _, _ in rated], yerr=[s for _, _, s, _, _ in rated], fmt="o",
                color=color, ecolor="#999999", capsize=3)
    ax.set_ylim(0.5, 7.5)
    ax.set_xlabel("trial")
    ax.set_ylabel("rating of %s (1..7), mean \u00b1 sd" % emotion)
    pairs = [(machine, m) for _, m, _, _, machine in rated if machine is not None]
    if pairs:
        bx.scatter([p[0] for p in pairs], [p[1] for p in pairs], color=color)
        if len(pairs) > 2 and np.std([p[0] for p in pairs]) > 0 and np.std([p[1] for p in pairs]) > 0:
            r = float(np.corrcoef([p[0] for p in pairs], [p[1] for p in pairs])[0, 1])
            bx.set_title("Pearson r = %.2f over %d trials" % (r, len(pairs)), fontsize=9)
    bx.set_xlim(-0.02, 1.02)
    bx.set_ylim(0.5, 7.5)
    bx.set_xlabel("machine score of %s" % emotion)
    bx.set_ylabel("mean human rating")
    fig.tight_layout()
    return fig
