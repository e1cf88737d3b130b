"""Analysis of a human-rating study: prototype vs BORFEO facial expressions.

Participants rate photos of the robot (stimuli) on a 1..7 scale for each of
the seven emotions.  This module

* loads and validates the long-format ratings CSV (:func:`load_ratings`) and
  the stimulus manifest written by the exporter (:func:`load_manifest`);
* reduces the ratings to one value per participant x condition x emotion
  cell: the *target* rating (the rating of the photo's target emotion) or the
  *normalized* rating (target rating / sum of the seven ratings of the photo),
  each averaged over the photos of the cell;
* runs the two-way repeated-measures ANOVA condition (prototype, borfeo) x
  emotion with pingouin, cross-checked against statsmodels ``AnovaRM``
  (:func:`two_way_rm_anova`);
* follows up with simple main effects of condition per emotion (paired
  t-tests, Holm- or Bonferroni-corrected; :func:`simple_effects`);
* correlates the machine score of each stimulus with its mean human rating,
  per target emotion (:func:`machine_human_correlation`);
* writes everything (CSV + Markdown tables, PNG plots, summary.md) to a
  folder (:func:`write_report`); :func:`main` is the ``analyze_ratings``
  command line.

No ROS here: this runs on any machine with the Python requirements.
"""

import argparse
import logging
import os
import sys
from dataclasses import dataclass, field
from typing import Dict, List, Optional

import numpy as np
import pandas as pd

from borfeo_ros.analysis.studies import study_stats

# The reading and the statistics live in their own modules; their public names stay reachable here
# (``ratings.load_ratings``, ``ratings.two_way_rm_anova``, ...), as before the split.
from borfeo_ros.analysis.studies.ratings_io import (  # noqa: F401
    AGREEMENT_TOL,
    CONDITIONS,
    INCOMPLETE_POLICIES,
    MANIFEST_REQUIRED,
    MAX_LISTED_PROBLEMS,
    MEASURE_TITLES,
    MEASURES,
    PADJUST_METHODS,
    RATING_MAX,
    RATING_MIN,
    RATINGS_COLUMNS,
    AnalysisError,
    RatingsFileError,
    load_manifest,
    load_ratings,
    validate_ratings,
)
from borfeo_ros.analysis.studies.ratings_stats import (  # noqa: F401
    ANOVA_COLUMNS,
    FEW_PARTICIPANTS,
    MIN_ERROR_DF,
    SOURCES,
    AnovaResult,
    TooFewParticipants,
    _emotions_in,
    cell_summary,
    machine_human_correlation,
    measure_cells,
    normalized_cells,
    pingouin_rm_anova,
    simple_effects,
    small_sample_warning,
    statsmodels_rm_anova,
    stimulus_means,
    stimulus_scores,
    target_cells,
    two_way_rm_anova,
)
from borfeo_ros.analysis.studies.tables import to_markdown  # noqa: F401

# --------------------------------------------------------------------------
# The whole study
# --------------------------------------------------------------------------

@dataclass
class StudyAnalysis:
    """Everything :func:`analyze_study` computes, keyed by measure ("target", "normalized")."""
    source: str
    participants: List[str]
    dropped: Dict[str, str]
    emotions: List[str]
    stimuli: pd.DataFrame
    cells: Dict[str, pd.DataFrame] = field(default_factory=dict)
    summary: Dict[str, pd.DataFrame] = field(default_factory=dict)
    anova: Dict[str, AnovaResult] = field(default_factory=dict)
    simple: Dict[str, pd.DataFrame] = field(default_factory=dict)
    correlation: Dict[str, Optional[pd.DataFrame]] = field(default_factory=dict)
    padjust: str = "holm"
    alpha: float = 0.05
    has_machine_scores: bool = False
    recognition: Optional[pd.DataFrame] = None
    confusion: Dict[str, pd.DataFrame] = field(default_factory=dict)
    mixed: Dict[str, study_stats.MixedResult] = field(default_factory=dict)
    mixed_vs_anova: Dict[str, pd.DataFrame] = field(default_factory=dict)
    icc: Optional[pd.DataFrame] = None
    rater_agreement: Optional[pd.DataFrame] = None
    power: Optional[pd.DataFrame] = None
    attention: Optional[pd.DataFrame] = None
    attention_dropped: bool = False
    notes: List[str] = field(default_factory=list)
    # {output name ("anova_target", "simple_effects_normalized"): the sentence saying why it was not computed}
    refused: Dict[str, str] = field(default_factory=dict)


def analyze_study(ratings, manifest=None, padjust="holm", alpha=0.05, attention=None, drop_inattentive=False,
                  max_failed_checks=0, mixed=True):
    """Run the whole analysis on validated ratings (from :func:`load_ratings`).

    ``attention``: the questionnaire's attention checks (a path or
    :func:`study_stats.load_attention`'s table); participants failing more
    than ``max_failed_checks`` are reported, and left out when
    ``drop_inattentive``.  ``mixed=False`` skips the mixed model (seconds
    per measure on a 40 x 40 study).  A test the sample is too small for is
    not computed: ``refused`` says why, and everything else is.
    """
    if manifest is not None and (not isinstance(manifest, pd.DataFrame) or "line" not in manifest.columns):
        manifest = load_manifest(manifest)
    att = None
    if attention is not None:
        checks = attention if isinstance(attention, pd.DataFrame) else study_stats.load_attention(attention)
        att = study_stats.attention_failures(checks, max_failed_checks)
        failing = att[att["fails"] & att["participant"].isin(set(ratings["participant"]))]["participant"]
        if drop_inattentive and len(failing):
            ratings = study_stats.drop_participants(
                ratings, failing, "failed more than %d attention check(s)" % int(max_failed_checks))
    stim = stimulus_means(ratings, manifest)
    res = StudyAnalysis(source=ratings.attrs.get("source", "<ratings>"),
                        participants=sorted(ratings["participant"].unique().tolist()),
                        dropped=dict(ratings.attrs.get("dropped", {})),
                        emotions=_emotions_in(ratings["target"]), stimuli=stim,
                        padjust=padjust, alpha=alpha,
                        has_machine_scores=bool(np.isfinite(stim["machine_score"].to_numpy(float)).any()))
    for m in MEASURES:
        cells = measure_cells(ratings, m)
        res.cells[m] = cells
        res.summary[m] = cell_summary(cells)
        try:
            res.anova[m] = two_way_rm_anova(cells, measure=m)
        except TooFewParticipants as e:
            res.refused["anova_" + m] = str(e)
        try:
            res.simple[m] = simple_effects(cells, padjust=padjust, alpha=alpha, measure=m)
        except TooFewParticipants as e:
            res.refused["simple_effects_" + m] = str(e)
        res.correlation[m] = machine_human_correlation(stim, m) if res.has_machine_scores else None
        if mixed:
            try:
                res.mixed[m] = study_stats.mixed_model(ratings, m)
            except TooFewParticipants as e:
                res.refused["mixed_" + m] = str(e)
            except (RuntimeError, np.linalg.LinAlgError, ValueError) as e:
                res.notes.append("mixed model of the %s measure failed: %s" % (m, e))
            else:
                if m in res.anova:
                    res.mixed_vs_anova[m] = study_stats.compare_with_anova(res.mixed[m], res.anova[m].table, alpha)
                res.notes.extend(res.mixed[m].notes)
    res.recognition = study_stats.recognition(ratings)
    res.confusion = {c: study_stats.confusion_matrix(ratings, c) for c in CONDITIONS}
    if len(res.participants) >= 2:
        res.icc, res.rater_agreement = study_stats.rater_reliability(ratings)
    res.power = study_stats.power_analysis(res.cells["target"], alpha=alpha)
    res.attention, res.attention_dropped = att, bool(drop_inattentive)
    return res


_ANOVA_HEADERS = {"Source": "Source", "SS": "SS", "ddof1": "NDF", "ddof2": "DDF", "MS": "Mean squares",
                  "F": "F", "p_unc": "p-unc", "p_GG_corr": "p-GG-corr", "eps": "eps",
                  "np2": "partial eta sq."}


def _p(p):
    if not np.isfinite(p):
        return "n/a"
    return "< 0.001" if p < 0.001 else "= %.3f" % p


def write_report(analysis, out_dir, plots=True):
    """Write tables (CSV + Markdown), PNG plots and summary.md; returns the written paths."""
    os.makedirs(out_dir, exist_ok=True)
    written = []

    a = analysis
    warning = small_sample_warning(len(a.participants))

    def table(df, name, md=True, notes=()):
        p = os.path.join(out_dir, name + ".csv")
        df.to_csv(p, index=False)
        written.append(p)
        if md:
            p = os.path.join(out_dir, name + ".md")
            with open(p, "w") as f:
                f.write(to_markdown(df) + "".join("\n**%s.**\n" % n for n in notes if n))
            written.append(p)

    def refused(name, stale=()):
        """<name>.md holds the sentence; an earlier analysis's tables of these names would read as this one's."""
        for stem in (name,) + tuple(stale):
            for ext in (".csv", ".md"):
                if os.path.exists(os.path.join(out_dir, stem + ext)):
                    os.remove(os.path.join(out_dir, stem + ext))
        p = os.path.join(out_dir, name + ".md")
        with open(p, "w") as f:
            f.write(a.refused[name] + "\n")
        written.append(p)

    table(a.stimuli, "stimuli")
    for m in MEASURES:
        table(a.cells[m], "cells_%s" % m, md=False)
        table(a.summary[m], "cell_means_%s" % m)
        if m in a.anova:
            untested = ["%s: %s" % kv for kv in a.anova[m].untested.items()]
            table(a.anova[m].table, "anova_%s" % m, notes=untested + [warning])
            table(a.anova[m].agreement, "anova_%s_check" % m)
        else:
            refused("anova_%s" % m, stale=("anova_%s_check" % m,))
        if m in a.simple:
            table(a.simple[m], "simple_effects_%s" % m, notes=[warning])
        else:
            refused("simple_effects_%s" % m)
        if a.correlation[m] is not None:
            table(a.correlation[m], "correlation_%s" % m)
        if m in a.mixed:
            table(a.mixed[m].fixed, "mixed_%s" % m, notes=[warning])
            if m in a.mixed_vs_anova:
                table(a.mixed_vs_anova[m], "mixed_vs_anova_%s" % m)
        elif "mixed_" + m in a.refused:
            refused("mixed_%s" % m, stale=("mixed_vs_anova_%s" % m,))
    table(a.recognition, "recognition")
    for c, cm in a.confusion.items():
        table(cm.reset_index(), "confusion_%s" % c)
    if a.icc is not None:
        table(a.icc, "icc")
        table(a.rater_agreement, "rater_agreement")
    table(a.power, "power")
    if a.attention is not None:
        table(a.attention, "attention")
    figs = {}
    if plots:
        from borfeo_ros.analysis.studies import rating_plots
        for m in MEASURES:
            p = os.path.join(out_dir, "means_%s.png" % m)
            rating_plots.plot_cell_means(a.summary[m], p, ylabel=MEASURE_TITLES[m],
                                         ylim=(1, 7) if m == "target" else None)
            written.append(p)
            figs["means_" + m] = p
            if a.correlation[m] is not None:
                p = os.path.join(out_dir, "correlation_%s.png" % m)
                rating_plots.plot_correlation(a.stimuli, a.correlation[m], p, measure=m,
                                              ylabel="mean human " + MEASURE_TITLES[m])
                written.append(p)
                figs["correlation_" + m] = p
        p = os.path.join(out_dir, "confusion.png")
        rating_plots.plot_confusion(a.confusion, p)
        written.append(p)
        figs["confusion"] = p
    p = os.path.join(out_dir, "summary.md")
    with open(p, "w") as f:
        f.write(summary_markdown(a, figs))
    written.append(p)
    return written


def summary_markdown(a, figs=None):
    """The human-readable summary (Markdown) of a :class:`StudyAnalysis`."""
    figs = figs or {}
    n_stim = a.stimuli.groupby("condition").size().to_dict()
    out = ["# Rating study analysis", "",
           "- ratings: `%s`" % a.source,
           "- participants analysed: %d" % len(a.participants),
           "- target emotions: %s" % ", ".join(a.emotions),
           "- stimuli: %s" % ", ".join("%d %s" % (n_stim.get(c, 0), c) for c in CONDITIONS),
           "- simple effects corrected with %s over %d emotions; alpha = %g"
           % (a.padjust.capitalize(), len(a.emotions), a.alpha)]
    if a.dropped:
        out += ["", "## Dropped participants (on_incomplete=drop)", ""]
        out += ["- `%s`: %s" % (p, why) for p, why in sorted(a.dropped.items())]
    beside = _beside(small_sample_warning(len(a.participants)))
    for m in MEASURES:
        out += ["", "## %s" % MEASURE_TITLES[m].capitalize(), ""]
        out += _anova_markdown(a.anova[m], beside) if m in a.anova else ["**%s**" % a.refused["anova_" + m]]
        if m in a.simple:
            shown = ["emotion", "n", "mean_prototype", "mean_borfeo", "mean_diff", "T", "dof", "p_unc", "p_corr",
                     "significant", "cohen_d"] + (["note"] if a.simple[m]["note"].astype(bool).any() else [])
            out += ["", "Simple main effects of condition per emotion (paired t-tests, borfeo - prototype)%s:"
                    % beside, "", to_markdown(a.simple[m][shown])]
        else:
            out += ["", "**%s**" % a.refused["simple_effects_" + m], ""]
        out += ["Cell means with 95% CI (t-based, over participants):", "", to_markdown(a.summary[m])]
        if "means_" + m in figs:
            out += ["![means](%s)" % os.path.basename(figs["means_" + m]), ""]
        if a.correlation[m] is not None:
            out += ["Pearson correlation of machine score vs mean human rating, per target emotion:", "",
                    to_markdown(a.correlation[m])]
            if "correlation_" + m in figs:
                out += ["![correlation](%s)" % os.path.basename(figs["correlation_" + m]), ""]
        if m in a.mixed:
            out += _mixed_markdown(a.mixed[m], a.mixed_vs_anova.get(m), a.alpha, beside)
        elif "mixed_" + m in a.refused:
            out += ["**%s**" % a.refused["mixed_" + m], ""]
    if not a.has_machine_scores:
        out += ["", "No machine scores (no manifest, or no `machine_score` values): correlation skipped."]
    out += _reviewer_markdown(a, figs)
    return "\n".join(out) + "\n"


def _beside(warning):
    """The small-sample warning as it follows a p-value in the summary, or ""."""
    return " (**%s**)" % warning if warning else ""


def _anova_markdown(an, beside):
    out = ["Two-way repeated-measures ANOVA, condition (prototype, borfeo) x emotion "
           "(pingouin; F and p agree with statsmodels AnovaRM to %g):" % an.tol, "",
           to_markdown(an.table.rename(columns=_ANOVA_HEADERS))]
    for r in an.table.itertuples():
        if r.Source in an.untested:
            out.append("- %s: %s" % (r.Source, an.untested[r.Source]))
            continue
        out.append("- %s: F(%d, %d) = %.2f, p %s, partial eta sq. = %.3f%s%s"
                   % (r.Source, r.ddof1, r.ddof2, r.F, _p(r.p_unc), r.np2,
                      "" if r.ddof1 == 1 or not hasattr(r, "p_GG_corr")
                      else " (Greenhouse-Geisser p %s)" % _p(r.p_GG_corr), beside))
    return out


def _mixed_markdown(mx, cmp, alpha, beside=""):
    c, i, v = mx.condition, mx.interaction, mx.variances
    out = ["Linear mixed model (statsmodels MixedLM, REML, %s; participants and stimuli as crossed random "
           "intercepts, %d ratings%s):" % (mx.method, mx.n_obs, "" if mx.converged else ", NOT converged"), "",
           "- borfeo - prototype = %.3f (SE %.3f), z = %.2f, p %s%s"
           % (c["estimate"], c["se"], c["z"], _p(c["p"]), beside),
           "- condition x emotion: Wald chi2(%d) = %.2f, p %s%s" % (i["df"], i["chi2"], _p(i["p"]), beside),
           "- variances: participant %.3g, stimulus %.3g, residual %.3g"
           % (v["participant"], v["stimulus"], v["residual"]), ""]
    if cmp is None:
        return out + ["No comparison with the RM-ANOVA: it was not computed.", ""]
    out.append(to_markdown(cmp))
    for r in cmp.itertuples():
        if r.agree is False:
            out += ["**The mixed model and the RM-ANOVA disagree on %s** (alpha %g): RM-ANOVA p %s, mixed model "
                    "p %s. The RM-ANOVA averages the photos of a cell and generalises over participants only; the "
                    "mixed model also treats the photos as a sample, so a difference carried by these particular "
                    "photos does not count as an effect of the condition there." % (r.effect, alpha, _p(r.p_rm_anova),
                                                                                     _p(r.p_mixed)), ""]
    if all(r.agree for r in cmp.itertuples()):
        out += ["The mixed model agrees with the RM-ANOVA on the condition effect and the interaction "
                "(alpha %g)." % alpha, ""]
    return out


def _reviewer_markdown(a, figs):
    out = ["", "## Recognition", "",
           "The emotion a rater saw is the one they rated highest (a tie shares the vote). Recognition rate per "
           "target (most_confused: the other emotion seen most, \"none\" where no answer named another), and "
           "Wagner's unbiased hit rate hu = hits^2 / (stimuli of the target x answers naming it), which does not "
           "reward answering one emotion for everything; hu_chance is what random answers with the same answer "
           "shares get, hu_t and hu_p test arcsin(sqrt(hu)) against it over raters:", "",
           to_markdown(a.recognition), "Confusion matrices (rows: target, columns: emotion seen; "
           "each row sums to 1):", ""]
    for c, m in a.confusion.items():
        out += ["%s:" % c, "", to_markdown(m.reset_index(), digits=2)]
    if "confusion" in figs:
        out += ["![confusion](%s)" % os.path.basename(figs["confusion"]), ""]
    if a.icc is not None:
        agree = a.rater_agreement
        out += ["## Rater reliability", "",
                "Intraclass correlations over the %d rated items (stimulus x rated emotion), raters = "
                "participants (pingouin intraclass_corr). ICC(A,1): one rater; ICC(A,k): the mean of all %d."
                % (a.icc["df1"].iloc[0] + 1, len(a.participants)), "", to_markdown(a.icc),
                "Raters least in agreement with the others (Pearson r with the mean of the other raters):", "",
                to_markdown(agree.head(5))]
    if a.attention is not None:
        fail = a.attention[a.attention["fails"]]
        out += ["## Attention checks", "",
                "%d participant(s) answered checks; %d failed (more than the allowed failures): %s. %s"
                % (len(a.attention), len(fail), ", ".join(fail["participant"]) or "none",
                   "They are left out of every analysis above." if a.attention_dropped and len(fail) else
                   ("They are still in the analysis (analyze_ratings --drop-inattentive leaves them out)."
                    if len(fail) else "")), "", to_markdown(a.attention)]
    pw = a.power
    main = pw.iloc[0]
    out += ["## Power for the next study", "",
            "Paired borfeo - prototype differences of the target rating per participant (Cohen's dz), at the "
            "observed effect size; per emotion at alpha / %d (Bonferroni). Observed effect sizes are noisy: "
            "take the n as a planning figure." % len(a.emotions), "",
            to_markdown(pw),
            "- condition, all emotions: dz = %.2f, power now %.2f with %d participants; %s participants for 80%% "
            "power, %s for 90%%." % (main["dz"], main["power_now"], main["n"], _fmt_n(main["n_for_80"]),
                                      _fmt_n(main["n_for_90"]))]
    if a.notes:
        out += ["", "## Notes", ""] + ["- %s" % n for n in a.notes]
    return out


def _fmt_n(n):
    return "%d" % n if np.isfinite(n) else "n/a (no effect to detect)"


def run_analysis(ratings_path, out_dir, manifest_path=None, on_incomplete="error", padjust="holm",
                 alpha=0.05, plots=True, attention_path=None, drop_inattentive=False, max_failed_checks=0,
                 mixed=True):
    """Load, validate, analyse and write the report; returns the :class:`StudyAnalysis`."""
    manifest = load_manifest(manifest_path) if manifest_path else None
    ratings = load_ratings(ratings_path, manifest=manifest, on_incomplete=on_incomplete)
    analysis = analyze_study(ratings, manifest, padjust=padjust, alpha=alpha, attention=attention_path,
                             drop_inattentive=drop_inattentive, max_failed_checks=max_failed_checks, mixed=mixed)
    write_report(analysis, out_dir, plots=plots)
    return analysis


def build_parser():
    """`rosrun borfeo analyze_ratings`'s command line."""
    p = argparse.ArgumentParser(
        prog="analyze_ratings",
        description="Analyse a prototype-vs-borfeo rating study: RM-ANOVA condition x emotion on target and "
                    "normalized ratings, simple effects, machine-vs-human correlation, plots.")
    p.add_argument("ratings", nargs="?", help="long-format ratings CSV (participant, stimulus, condition, "
                                              "target, rated, rating)")
    p.add_argument("-m", "--manifest", help="manifest.csv of the exported stimuli (checks stimuli, supplies "
                                            "condition/target if absent and the machine scores)")
    p.add_argument("-o", "--out", help="output folder (created)")
    p.add_argument("--on-incomplete", choices=INCOMPLETE_POLICIES, default="error",
                   help="participant with missing/duplicate ratings: error (default) or drop (reported)")
    p.add_argument("--padjust", choices=PADJUST_METHODS, default="holm",
                   help="correction of the simple-effect p-values over emotions (default holm)")
    p.add_argument("--alpha", type=float, default=0.05)
    p.add_argument("--no-plots", action="store_true", help="tables only")
    p.add_argument("--demo", metavar="DIR",
                   help="write a synthetic study (ratings.csv, manifest.csv) to DIR and analyse it into DIR/analysis")
    p.add_argument("--seed", type=int, default=0, help="seed of --demo")
    p.add_argument("--attention", metavar="CSV",
                   help="attention checks (the questionnaire's attention.csv; default: attention.csv beside "
                        "the ratings file, when there is one)")
    p.add_argument("--drop-inattentive", action="store_true",
                   help="leave out participants who failed more than --max-failed-checks attention checks")
    p.add_argument("--max-failed-checks", type=int, default=0, help="failed checks allowed (default 0)")
    p.add_argument("--no-mixed", action="store_true", help="skip the mixed model (faster)")
    p.add_argument("--mode", choices=("likert", "pairwise"), default="likert",
                   help="pairwise: RATINGS is a pairwise study's comparisons.csv; Bradley-Terry scores per "
                        "stimulus (needs -m)")
    p.add_argument("--likert", metavar="CSV", help="pairwise: a Likert ratings file of the same stimuli, to set "
                                                   "the Bradley-Terry scores beside their mean target ratings")
    p.add_argument("--interval", choices=("fisher", "bootstrap"), default="fisher",
                   help="pairwise: Wald intervals from the Fisher information (default) or a bootstrap over "
                        "participants")
    return p


def _main_pairwise(args):
    from borfeo_ros.analysis.studies import pair_study
    if not args.ratings or not args.out:
        build_parser().error("COMPARISONS and --out are required")
    try:
        r = pair_study.run_pairwise(args.ratings, args.out, args.manifest, likert_path=args.likert,
                                    on_incomplete=args.on_incomplete, interval=args.interval,
                                    plots=not args.no_plots, seed=args.seed)
    except (RatingsFileError, OSError) as e:
        print("error: %s" % e, file=sys.stderr)
        return 2
    except (AnalysisError, ValueError) as e:
        print("error: %s" % e, file=sys.stderr)
        return 1
    print("%d comparisons by %d participants; Bradley-Terry scores of %d stimuli"
          % (r["n_comparisons"], r["n_participants"], len(r["scores"])))
    if r["agreement"] is not None:
        for a in r["agreement"].itertuples():
            print("%s: Spearman rho with the Likert means %.2f (n = %d)" % (a.target, a.spearman, a.n))
    print("report: %s" % os.path.join(args.out, "summary.md"))
    return 0


def main(argv=None):
    """``analyze_ratings`` command line; returns the exit status (2: bad input file)."""
    args = build_parser().parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(levelname)s: %(message)s")
    if args.mode == "pairwise":
        return _main_pairwise(args)
    if args.demo:
        from borfeo_ros.analysis.studies import synthetic
        ratings_path, manifest_path = synthetic.write_demo(args.demo, seed=args.seed)
        out = args.out or os.path.join(args.demo, "analysis")
    else:
        if not args.ratings or not args.out:
            build_parser().error("RATINGS and --out are required (or --demo DIR)")
        ratings_path, manifest_path, out = args.ratings, args.manifest, args.out
    attention = args.attention or study_stats.attention_path_beside(ratings_path)
    if attention and not args.attention:
        print("attention checks: %s" % attention, file=sys.stderr)
    if args.drop_inattentive and not attention:
        build_parser().error("--drop-inattentive needs attention checks (--attention CSV)")
    try:
        a = run_analysis(ratings_path, out, manifest_path=manifest_path, on_incomplete=args.on_incomplete,
                         padjust=args.padjust, alpha=args.alpha, plots=not args.no_plots, attention_path=attention,
                         drop_inattentive=args.drop_inattentive, max_failed_checks=args.max_failed_checks,
                         mixed=not args.no_mixed)
    except RatingsFileError as e:
        print("error: %s" % e, file=sys.stderr)
        return 2
    except AnalysisError as e:
        print("error: %s" % e, file=sys.stderr)
        return 1
    for p, why in sorted(a.dropped.items()):
        print("dropped participant %s: %s" % (p, why), file=sys.stderr)
    line = "%d participants" % len(a.participants)
    warning = small_sample_warning(len(a.participants))
    if "target" in a.anova:
        an = a.anova["target"]
        line += "; target ratings: " + "; ".join(
            "%s not tested (zero error variance)" % r.Source if r.Source in an.untested else
            "%s F(%d,%d)=%.2f p=%.3g" % (r.Source, r.ddof1, r.ddof2, r.F, r.p_unc) for r in an.table.itertuples())
        line += " (%s)" % warning if warning else ""
    print(line)
    for why in a.refused.values():
        print(why)
    print("report: %s" % os.path.join(out, "summary.md"))
    return 0
