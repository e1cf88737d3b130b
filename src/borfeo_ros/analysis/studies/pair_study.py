"""A pairwise rating study: its design (pairs.csv), its answers (comparisons.csv) and their analysis.

In a pairwise study a participant sees two photos of the same target emotion
side by side and answers "which looks more <emotion>?": left, right or about
the same. Absolute 1..7 ratings drift and each rater uses the scale
differently; a choice between two faces does not depend on how a rater uses
a scale.

* :func:`write_pair_design` -- ``pairs.csv`` in an export folder:
  ``participant, position, group, stimulus_a (left), stimulus_b (right)``,
  drawn by :func:`pairwise.pair_orders` within each target emotion (each
  stimulus equally often to a participant, no pair twice, pairs spread over
  participants, sides alternated). ``export_stimuli --mode pairwise`` and
  ``rating_study --mode pairwise`` (when the export has none yet) write it.
* ``comparisons.csv`` (written by the questionnaire, :mod:`borfeo_web.pair_store`):
  ``participant, position, target, stimulus_a, stimulus_b, choice`` with
  choice ``a`` (the left photo), ``b`` (the right one) or ``tie``;
  :func:`load_comparisons` reads and checks it.
* :func:`analyze_pairwise` -- Bradley-Terry scores per stimulus, fitted per
  target emotion (pairs are only asked within one, so scores of different
  emotions are not on one scale), with intervals; beside the Likert results of
  the same stimuli when a ratings file is given (:func:`pairwise.against_likert`
  on the mean target rating). :func:`write_pairwise_report` writes the tables,
  a plot and summary.md; ``analyze_ratings --mode pairwise`` runs both.

No ROS here.
"""

import csv
import os
from types import SimpleNamespace

import pandas as pd
import yaml

from borfeo_ros.analysis.studies.pairwise import CHOICES, against_likert, bradley_terry, pair_orders
from borfeo_ros.analysis.studies.ratings_io import RatingsFileError, load_manifest, load_ratings
from borfeo_ros.analysis.studies.study_design import DEFAULT_PARTICIPANTS, QUESTION_ADJECTIVES
from borfeo_ros.analysis.studies.tables import to_markdown

PAIRS_FILE = "pairs.csv"
PAIRS_HEADER = ["participant", "position", "group", "stimulus_a", "stimulus_b"]
COMPARISONS_HEADER = ["participant", "position", "target", "stimulus_a", "stimulus_b", "choice"]
INTERVALS = ("fisher", "bootstrap")


def _export_info(export_dir):
    path = os.path.join(export_dir, "export.yaml")
    if not os.path.isfile(path):
        return {}
    with open(path) as f:
        info = yaml.safe_load(f) or {}
    return info if isinstance(info, dict) else {}


def write_pair_design(export_dir, n_participants=None, seed=None, pairs_per_group=None, overwrite=False):
    """Write ``<export_dir>/pairs.csv`` and return it as a DataFrame.

    The pairs are drawn within each target emotion of ``manifest.csv`` by
    :func:`pairwise.pair_orders`. ``n_participants`` and ``seed`` default to
    the export's (``export.yaml``), so the pairwise participants are the
    Likert study's codes. ``pairs_per_group``: pairs per emotion and
    participant (default every pair of the emotion's stimuli once). An existing
    pairs.csv is kept and returned unless ``overwrite``.
    """
    path = os.path.join(export_dir, PAIRS_FILE)
    if os.path.isfile(path) and not overwrite:
        return read_pairs(path)
    info = _export_info(export_dir)
    manifest = load_manifest(os.path.join(export_dir, "manifest.csv"))
    n = int(n_participants if n_participants is not None else info.get("n_participants", DEFAULT_PARTICIPANTS))
    sd = int(seed if seed is not None else info.get("seed", 0))
    groups = dict(zip(manifest["stimulus"], manifest["target"]))
    try:
        pairs = pair_orders(list(groups), n, sd, groups=groups, pairs_per_group=pairs_per_group)
    except ValueError as e:
        raise RatingsFileError("%s: no pairwise design: %s" % (os.path.join(export_dir, "manifest.csv"), e)) from None
    pairs.to_csv(path, index=False)
    return pairs


def read_pairs(path):
    """pairs.csv as a DataFrame (columns PAIRS_HEADER), checked for its header."""
    if not os.path.isfile(path):
        raise RatingsFileError("%s: no such file (export_stimuli --mode pairwise writes it)" % path)
    df = pd.read_csv(path, dtype=str, keep_default_na=False)
    if list(df.columns) != PAIRS_HEADER:
        raise RatingsFileError("%s: line 1: expected the header %s" % (path, ",".join(PAIRS_HEADER)))
    df["position"] = df["position"].astype(int)
    return df


def load_comparisons(path, manifest=None):
    """comparisons.csv, checked: every choice a/b/tie, known stimuli of one target, no pair answered twice.

    Raises :class:`RatingsFileError` naming the file, the line and the column.
    """
    with open(path, newline="", encoding="utf-8-sig") as f:
        reader = csv.DictReader(f)
        missing = [c for c in COMPARISONS_HEADER if c not in (reader.fieldnames or ())]
        if missing:
            raise RatingsFileError("%s: line 1: missing column(s) %s" % (path, ", ".join(missing)))
        rows = [(reader.line_num, r) for r in reader]
    key = None if manifest is None else dict(zip(manifest["stimulus"], manifest["target"]))
    problems, seen, out = [], {}, []
    for line, r in rows:
        r = {k: (v or "").strip() for k, v in r.items() if k in COMPARISONS_HEADER}
        if r["choice"] not in CHOICES:
            problems.append("line %d, column 'choice': %r is not one of %s" % (line, r["choice"], ", ".join(CHOICES)))
        for col in ("stimulus_a", "stimulus_b"):
            if key is not None and r[col] not in key:
                problems.append("line %d, column '%s': %r is not in the manifest" % (line, col, r[col]))
            elif key is not None and key[r[col]] != r["target"]:
                problems.append("line %d, column '%s': %s has target %s in the manifest, not %s"
                                % (line, col, r[col], key[r[col]], r["target"]))
        pair = (r["participant"], frozenset((r["stimulus_a"], r["stimulus_b"])))
        if pair in seen:
            problems.append("line %d: participant %s answered the pair %s / %s already on line %d"
                            % (line, r["participant"], r["stimulus_a"], r["stimulus_b"], seen[pair]))
        seen[pair] = line
        out.append(r)
    if problems:
        raise RatingsFileError("%s: %d problem(s): %s" % (path, len(problems), "; ".join(problems[:10])))
    if not out:
        raise RatingsFileError("%s: no comparisons" % path)
    return pd.DataFrame(out, columns=COMPARISONS_HEADER)


def likert_means(ratings):
    """Per stimulus, the mean rating of its target emotion over participants (a loaded ratings table)."""
    t = ratings[ratings["rated"] == ratings["target"]]
    return t.groupby("stimulus")["rating"].mean()


def analyze_pairwise(comparisons, manifest, likert=None, interval="fisher", ridge=0.1, level=0.95, seed=0):
    """Bradley-Terry scores per target emotion, and their agreement with Likert means when ``likert`` is given.

    ``comparisons``: as :func:`load_comparisons` returns; ``manifest``: the
    export's; ``likert``: stimulus -> mean target rating (:func:`likert_means`).
    ``interval`` "bootstrap" resamples participants. Returns a dict with
    ``scores`` (target, stimulus, condition, score, se, ci_low, ci_high, wins,
    losses, ties, n, win_share, rank; and likert), ``agreement`` (one row per
    target and ``all``, the scores centred within each target), ``n_participants``,
    ``n_comparisons`` and ``notes``.
    """
    if interval not in INTERVALS:
        raise ValueError("interval must be one of %s, got %r" % (", ".join(INTERVALS), interval))
    cond = dict(zip(manifest["stimulus"], manifest["condition"]))
    tables, notes, agree = [], [], []
    for target, g in comparisons.groupby("target", sort=True):
        stims = sorted(set(manifest.loc[manifest["target"] == target, "stimulus"]))
        fit = bradley_terry(g, stimuli=stims, ridge=ridge, interval=interval, level=level,
                            resample="participants", seed=seed)
        notes += ["%s: %s" % (target, n) for n in fit.notes]
        t = fit.scores.copy()
        t.insert(0, "target", target)
        t.insert(2, "condition", t["stimulus"].map(cond))
        t["rank"] = t["score"].rank(ascending=False, method="min").astype(int)
        if likert is not None:
            lt, summary = against_likert(fit, likert, level=level)
            t = t.merge(lt[["stimulus", "likert"]], on="stimulus", how="left")
            agree.append(dict(target=target, **summary))
        tables.append(t.sort_values("score", ascending=False))
    scores = pd.concat(tables, ignore_index=True)
    agreement = None
    if likert is not None:
        pooled = scores.dropna(subset=["likert"]).copy()
        pooled["likert"] = pooled["likert"] - pooled.groupby("target")["likert"].transform("mean")
        # against_likert reads only .scores (stimulus, score)
        _, summary = against_likert(SimpleNamespace(scores=pooled[["stimulus", "score"]]),
                                    pooled.set_index("stimulus")["likert"], level=level)
        agree.append(dict(target="all", **summary))
        agreement = pd.DataFrame(agree)
    return dict(scores=scores, agreement=agreement, n_participants=int(comparisons["participant"].nunique()),
                n_comparisons=int(len(comparisons)), interval=interval, level=level, notes=notes)


def _plot(scores, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    targets = list(dict.fromkeys(scores["target"]))
    fig, axes = plt.subplots(1, len(targets), figsize=(4.2 * len(targets), 3.8), squeeze=False)
    for ax, t in zip(axes[0], targets):
        g = scores[scores["target"] == t].sort_values("score")
        y = range(len(g))
        colors = ["tab:orange" if c == "borfeo" else "tab:blue" for c in g["condition"]]
        ax.errorbar(g["score"], y, xerr=[g["score"] - g["ci_low"], g["ci_high"] - g["score"]], fmt="none",
                    ecolor="grey", capsize=3)
        ax.scatter(g["score"], y, c=colors, zorder=3)
        ax.set_yticks(list(y))
        ax.set_yticklabels(["%s (%s)" % (s, c) for s, c in zip(g["stimulus"], g["condition"])], fontsize=8)
        ax.axvline(0, color="k", lw=0.5)
        ax.set_title("which looks more %s?" % QUESTION_ADJECTIVES.get(t, t), fontsize=10)
        ax.set_xlabel("Bradley-Terry score (logit)")
    from matplotlib.lines import Line2D
    fig.legend([Line2D([], [], marker="o", ls="", color=c) for c in ("tab:orange", "tab:blue")],
               ["borfeo", "prototype"], loc="lower right", fontsize=8, ncol=2)
    fig.tight_layout(rect=(0, 0.04, 1, 1))
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write_pairwise_report(result, out_dir, plots=True):
    """bt_scores.{csv,md}, bt_vs_likert.{csv,md} (with Likert ratings), bt_scores.png, summary.md; returns the paths."""
    os.makedirs(out_dir, exist_ok=True)
    paths = []
    s = result["scores"]
    s.to_csv(os.path.join(out_dir, "bt_scores.csv"), index=False)
    with open(os.path.join(out_dir, "bt_scores.md"), "w") as f:
        f.write(to_markdown(s))
    paths += [os.path.join(out_dir, "bt_scores.csv"), os.path.join(out_dir, "bt_scores.md")]
    lines = ["# Pairwise study: Bradley-Terry scores", "",
             "%d comparisons by %d participants. Per target emotion, P(i looks more <emotion> than j) = "
             "1 / (1 + exp(-(s_i - s_j))); a tie counts half a win each way; scores sum to 0 within an emotion "
             "(a ridge of 0.1 keeps an always-chosen face finite). %d%% intervals: %s." % (
                 result["n_comparisons"], result["n_participants"], round(100 * result["level"]),
                 "Wald, from the observed Fisher information" if result["interval"] == "fisher"
                 else "bootstrap over participants"), "", to_markdown(s)]
    if plots:
        png = os.path.join(out_dir, "bt_scores.png")
        _plot(s, png)
        paths.append(png)
        lines += ["![Bradley-Terry scores](bt_scores.png)", ""]
    a = result["agreement"]
    if a is not None:
        a.to_csv(os.path.join(out_dir, "bt_vs_likert.csv"), index=False)
        with open(os.path.join(out_dir, "bt_vs_likert.md"), "w") as f:
            f.write(to_markdown(a))
        paths += [os.path.join(out_dir, "bt_vs_likert.csv"), os.path.join(out_dir, "bt_vs_likert.md")]
        lines += ["## Against the Likert ratings of the same stimuli", "",
                  "Spearman's rho and Pearson's r between the Bradley-Terry score and the mean rating of the "
                  "target emotion, per emotion and pooled (`all`: both centred within each emotion), with "
                  "Fisher-z intervals (empty below 4 stimuli):", "", to_markdown(a)]
    if result["notes"]:
        lines += ["Notes:", ""] + ["- %s" % n for n in result["notes"]] + [""]
    with open(os.path.join(out_dir, "summary.md"), "w") as f:
        f.write("\n".join(lines))
    paths.append(os.path.join(out_dir, "summary.md"))
    return paths


def run_pairwise(comparisons_path, out_dir, manifest_path, likert_path=None, on_incomplete="error",
                 interval="fisher", plots=True, seed=0):
    """``analyze_ratings --mode pairwise``: load, fit, write; returns the :func:`analyze_pairwise` result.

    ``likert_path``: a Likert ratings file of the same stimuli (loaded with
    ``on_incomplete`` as the Likert analysis does), for the comparison.
    """
    if not manifest_path:
        raise RatingsFileError("a pairwise study needs the manifest (-m manifest.csv): it names each stimulus's "
                               "condition and target")
    manifest = load_manifest(manifest_path)
    comparisons = load_comparisons(comparisons_path, manifest=manifest)
    likert = None
    if likert_path:
        likert = likert_means(load_ratings(likert_path, manifest=manifest, on_incomplete=on_incomplete))
    result = analyze_pairwise(comparisons, manifest, likert=likert, interval=interval, seed=seed)
    result["paths"] = write_pairwise_report(result, out_dir, plots=plots)
    return result


__all__ = ["COMPARISONS_HEADER", "PAIRS_FILE", "PAIRS_HEADER", "analyze_pairwise", "likert_means",
           "load_comparisons", "read_pairs", "run_pairwise", "write_pair_design", "write_pairwise_report"]
