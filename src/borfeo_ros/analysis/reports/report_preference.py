"""The report of a preference run: each trial's fitted utility and the graph of who was compared with whom.

The preference model is refitted from the run's log as resume does
(PreferenceProposer.restore_trials: every ok trial with the answers it
logged), so the utilities drawn are those of all the answers; each trial's
utility when it was told (its logged objective's source) is drawn beside.
"""

from collections import Counter

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from borfeo_ros.analysis.reports.report_model import run_space
from borfeo_ros.run.objective import PREFERENCE_OBJECTIVES

# The colour of a comparison's edge by its majority answer.
ANSWER_COLORS = {"trial": "#2a9d3a", "other": "#c0392b", "tie": "#999999"}


def is_preference(run):
    """True for a run whose objective is people's choices (preference, preference_blend)."""
    return run.meta.get("objective") in PREFERENCE_OBJECTIVES


def refit(run, robot_file=None):
    """(PreferenceProposer refitted to the run's logged answers, notes); ReportError when the run's
    space cannot be built."""
    from borfeo_ros.run.preference_optimizer import PreferenceProposer

    space, notes = run_space(run, robot_file)
    weight = run.meta.get("preference_weight", 0.5)
    proposer = PreferenceProposer(space, run.emotion, run.meta["objective"], weight=weight)
    proposer.restore_trials(run.trials)
    return proposer, notes


def majority(answers):
    """The most frequent choice among a pair's answers ('tie' when the others are level)."""
    counts = Counter(a["choice"] for a in answers)
    if counts["trial"] > counts["other"] and counts["trial"] >= counts["tie"]:
        return "trial"
    if counts["other"] > counts["trial"] and counts["other"] >= counts["tie"]:
        return "other"
    return "tie"


def comparison_rows(run, proposer):
    """Per trial that was shown beside another: (trial, partner, answers 'rater: choice', told utility,
    fitted utility or None for a trial not told)."""
    fitted = proposer.utilities()
    rows = []
    for t in run.trials:
        answers = t.get("comparisons") or []
        if t.get("partner") is None and not answers:
            continue
        told = (t.get("preference") or {}).get("utility")
        rows.append((t["index"], t.get("partner"), ", ".join("%s: %s" % (a["rater"], a["choice"]) for a in answers),
                     told, fitted.get(t["index"])))
    return rows


def plot_preference(run, proposer):
    """Left: each told trial's utility, refitted to every answer (dots) and when it was told (rings).
    Right: the comparison graph, each trial at its fitted utility, an edge per compared pair coloured
    by its majority answer (green: the new trial chosen, red: the earlier one, grey: about the same)."""
    fig = Figure(figsize=(10, 3.8))
    FigureCanvasAgg(fig)
    ax, bx = fig.add_subplot(1, 2, 1), fig.add_subplot(1, 2, 2)
    fitted = proposer.utilities()
    idx = sorted(fitted)
    ax.plot(idx, [fitted[i] for i in idx], "o", color="#1f4e9c", label="refitted to all answers")
    told = [(t["index"], t["preference"]["utility"]) for t in run.trials if (t.get("preference") or {}).get(
        "utility") is not None]
    if told:
        ax.plot([i for i, _ in told], [u for _, u in told], "o", mfc="none", color="#888888",
                label="when the trial was told")
    best = proposer.incumbent()
    if best is not None:
        ax.axhline(best["utility"], color="#2a9d3a", ls="-.", lw=1, label="final incumbent (trial %d)" % best["trial"])
    ax.set_xlabel("trial")
    ax.set_ylabel("utility (prior sd units)")
    ax.legend(fontsize=8)
    for t in run.trials:
        answers = t.get("comparisons") or []
        j = t.get("partner")
        if not answers or j is None or t["index"] not in fitted or j not in fitted:
            continue
        i = t["index"]
        bx.plot([j, i], [fitted[j], fitted[i]], "-", color=ANSWER_COLORS[majority(answers)], lw=1 + 0.5 * len(answers))
    bx.plot(idx, [fitted[i] for i in idx], "o", color="#1f4e9c", zorder=3)
    for i in idx:
        bx.annotate(str(i), (i, fitted[i]), fontsize=7, xytext=(3, 3), textcoords="offset points")
    bx.set_xlabel("trial")
    bx.set_ylabel("refitted utility")
    bx.set_title("compared pairs: green new chosen, red earlier chosen, grey about the same", fontsize=8)
    if not idx:
        ax.text(0.5, 0.5, "no told trial", ha="center", transform=ax.transAxes)
    fig.tight_layout()
    return fig


__all__ = ["comparison_rows", "is_preference", "majority", "plot_preference", "refit"]
