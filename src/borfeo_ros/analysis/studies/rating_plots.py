"""Plots of a rating study (PNG, matplotlib's Agg canvas; no display, no pyplot state)."""

import math

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from borfeo_ros.analysis.palette import EMOTION_COLORS
from borfeo_ros.analysis.studies.ratings_io import CONDITIONS

COLORS = {"prototype": "#8c8c8c", "borfeo": "#1f77b4"}
MARKERS = {"prototype": "o", "borfeo": "s"}


def _save(fig, path):
    FigureCanvasAgg(fig)
    fig.savefig(path, dpi=120)
    return path


def plot_cell_means(summary, path, ylabel="rating", ylim=None, title=None):
    """Grouped bars: mean per emotion x condition with 95% CI error bars.

    ``summary`` is :func:`borfeo_ros.analysis.studies.ratings.cell_summary`'s table.
    """
    emotions = list(dict.fromkeys(summary["emotion"]))
    fig = Figure(figsize=(max(5.0, 1.1 * len(emotions) + 1.5), 4.0))
    ax = fig.add_subplot(111)
    x = np.arange(len(emotions))
    width = 0.38
    for i, cond in enumerate(CONDITIONS):
        s = summary[summary["condition"] == cond].set_index("emotion").reindex(emotions)
        mean = s["mean"].to_numpy(float)
        err = np.vstack([mean - s["ci95_low"].to_numpy(float), s["ci95_high"].to_numpy(float) - mean])
        err = np.nan_to_num(err)
        ax.bar(x + (i - 0.5) * width, mean, width, yerr=err, capsize=3, color=COLORS[cond], label=cond,
               edgecolor="black", linewidth=0.5)
    ax.set_xticks(x)
    ax.set_xticklabels(emotions, rotation=20)
    ax.set_ylabel(ylabel)
    if ylim is not None:
        ax.set_ylim(*ylim)
    ax.set_title(title or "Mean per condition (error bars: 95% CI)", fontsize=10)
    ax.legend(frameon=False)
    ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    return _save(fig, path)


def plot_correlation(stimuli, correlation, path, measure="target", ylabel="mean human rating"):
    """Machine score vs mean human rating: one panel per target emotion with its regression line.

    ``stimuli`` from :func:`stimulus_means`, ``correlation`` from
    :func:`machine_human_correlation` (slope, intercept, r, p per emotion).
    """
    col = {"target": "mean_target", "normalized": "mean_normalized"}[measure]
    d = stimuli[np.isfinite(stimuli["machine_score"].to_numpy(float))]
    corr = correlation.set_index("emotion")
    emotions = [e for e in dict.fromkeys(stimuli["target"])]
    panels = len(emotions) + (1 if len(emotions) > 1 else 0)
    ncols = min(4, max(1, panels))
    nrows = int(math.ceil(panels / ncols))
    fig = Figure(figsize=(3.2 * ncols, 2.9 * nrows))
    for k, emo in enumerate(emotions):
        ax = fig.add_subplot(nrows, ncols, k + 1)
        g = d[d["target"] == emo]
        for cond in CONDITIONS:
            h = g[g["condition"] == cond]
            ax.scatter(h["machine_score"], h[col], c=COLORS[cond], marker=MARKERS[cond], label=cond,
                       edgecolors="black", linewidths=0.5, s=30)
        if emo in corr.index and np.isfinite(corr.loc[emo, "slope"]):
            xs = np.linspace(g["machine_score"].min(), g["machine_score"].max(), 20)
            ax.plot(xs, corr.loc[emo, "intercept"] + corr.loc[emo, "slope"] * xs, color="black", linewidth=1)
            ax.set_title("%s: r = %.2f, p = %.3g (n = %d)" % (emo, corr.loc[emo, "r"], corr.loc[emo, "p_val"],
                                                              corr.loc[emo, "n"]), fontsize=9)
        else:
            ax.set_title("%s (n = %d)" % (emo, len(g)), fontsize=9)
        ax.set_xlabel("machine score", fontsize=8)
        if k % ncols == 0:
            ax.set_ylabel(ylabel if len(ylabel) < 30 else "mean human rating", fontsize=8)
        ax.tick_params(labelsize=7)
        ax.grid(alpha=0.3)
        if k == 0:
            ax.legend(fontsize=7, frameon=False)
    if len(emotions) > 1:
        ax = fig.add_subplot(nrows, ncols, len(emotions) + 1)
        cmap = [EMOTION_COLORS[i % len(EMOTION_COLORS)] for i in range(len(emotions))]
        for color, emo in zip(cmap, emotions):
            g = d[d["target"] == emo]
            ax.scatter(g["machine_score"], g[col], color=color, s=14, label=emo)
            if emo in corr.index and np.isfinite(corr.loc[emo, "slope"]):
                xs = np.linspace(g["machine_score"].min(), g["machine_score"].max(), 20)
                ax.plot(xs, corr.loc[emo, "intercept"] + corr.loc[emo, "slope"] * xs, color=color, linewidth=1)
        ax.set_title("all target emotions", fontsize=9)
        ax.set_xlabel("machine score", fontsize=8)
        ax.tick_params(labelsize=7)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=6, frameon=False, ncol=2)
    fig.tight_layout()
    return _save(fig, path)


def plot_confusion(matrices, path, title="Which emotion raters saw (highest rating) per target"):
    """Heat maps side by side, one per condition: target (rows) x seen emotion (columns), shares 0..1.

    ``matrices``: {condition: DataFrame} from ``study_stats.confusion_matrix``.
    """
    conds = [c for c in CONDITIONS if c in matrices] + [c for c in matrices if c not in CONDITIONS]
    first = matrices[conds[0]]
    height = 0.42 * len(first.index) + 2.4
    fig = Figure(figsize=(4.4 * len(conds) + 1.6, height))
    # room below for the rotated emotion names, between the panels for the row labels
    fig.subplots_adjust(left=0.1, right=0.88, bottom=1.3 / height, top=1 - 0.6 / height, wspace=0.45)
    axes = [fig.add_subplot(1, len(conds), i + 1) for i in range(len(conds))]
    im = None
    for ax, cond in zip(axes, conds):
        m = matrices[cond]
        v = m.to_numpy(float)
        im = ax.imshow(v, cmap="Blues", vmin=0.0, vmax=1.0, aspect="auto")
        ax.set_xticks(range(len(m.columns)))
        ax.set_xticklabels(list(m.columns), rotation=45, ha="right", fontsize=8)
        ax.set_yticks(range(len(m.index)))
        ax.set_yticklabels(list(m.index), fontsize=8)
        for i in range(v.shape[0]):
            for j in range(v.shape[1]):
                if v[i, j] >= 0.005:
                    ax.text(j, i, "%.2f" % v[i, j], ha="center", va="center", fontsize=7,
                            color="white" if v[i, j] > 0.6 else "black",
                            fontweight="bold" if m.index[i] == m.columns[j] else "normal")
        ax.set_title(cond, fontsize=10)
        ax.set_xlabel("seen (highest rating)", fontsize=8)
    axes[0].set_ylabel("target emotion", fontsize=8)
    cax = fig.add_axes([0.9, 1.3 / height, 0.015, 1 - 1.9 / height])
    fig.colorbar(im, cax=cax)
    fig.suptitle(title, fontsize=10)
    return _save(fig, path)
