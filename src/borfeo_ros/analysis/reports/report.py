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
* ``index.html``: every run under the runs root (the reported runs' parent
  folder, or ``--runs-root``), newest first, linked to its report.

Every figure and image is embedded as a base64 data URI, so a page can be
copied, mailed and opened offline on its own; the only links are between
report pages. No ROS here.
"""

import argparse
import os
import sys
from dataclasses import dataclass
from typing import Dict, List

from borfeo_ros.analysis.reports.report_figures import (
    FAILED_STYLE,
    PHASE_STYLE,
    aggregate_best_so_far,
    data_uri,
    figure_png,
    plot_aggregate,
    plot_convergence,
    plot_scores,
    score_entries,
)
from borfeo_ros.analysis.reports.report_html import CSS, GALLERY_WIDTH, emotion_page, index_page, run_page
from borfeo_ros.analysis.reports.report_model import (
    DEFAULT_PD_DIMS,
    DEFAULT_PD_POINTS,
    DEFAULT_PD_SAMPLES,
    dimension_effects,
    model_description,
    plot_partial_dependence,
    rebuild_optimizer,
    resolve_robot_file,
)

# The pieces, by concern (report_run, _figures, _model, _html); their names stay report.<name>.
from borfeo_ros.analysis.reports.report_run import (
    ReportError,
    RunData,
    best_so_far,
    best_trial,
    confirmed_best,
    read_run,
    run_times,
    summary,
    top_trials,
)
from borfeo_ros.analysis.run_folders import RunFolderError, discover_runs
from borfeo_ros.emotions import EMOTIONS
from borfeo_ros.run.trial_record import DEFAULT_MIN_DISTANCE, DEFAULT_TOP_K

__all__ = ["CSS", "DEFAULT_MIN_DISTANCE", "DEFAULT_PD_DIMS", "DEFAULT_PD_POINTS", "DEFAULT_PD_SAMPLES",
           "DEFAULT_TOP_K", "FAILED_STYLE", "GALLERY_WIDTH", "PHASE_STYLE", "ReportError", "ReportResult", "RunData",
           "aggregate_best_so_far", "best_so_far", "best_trial", "build_parser", "confirmed_best", "data_uri",
           "default_out_dir", "dimension_effects", "emotion_page", "figure_png", "index_page", "main",
           "model_description", "plot_aggregate", "plot_convergence", "plot_partial_dependence", "plot_scores",
           "read_run", "rebuild_optimizer", "resolve_robot_file", "run_page", "run_times", "runs_under",
           "score_entries", "summary", "top_trials", "write_report"]


# --------------------------------------------------------------------------
# Writing a report
# --------------------------------------------------------------------------

@dataclass
class ReportResult:
    """What a report wrote: the index, a page per run and per emotion, notes and errors."""
    out_dir: str
    index: str
    run_pages: Dict[str, str]         # run dir -> page path
    emotion_pages: Dict[str, str]     # emotion -> page path
    notes: Dict[str, List[str]]       # run name -> notes
    errors: List[str]
    unread: List[str]                 # other run folders under the runs root that could not be read (indexed)


def default_out_dir(run_dirs):
    """Where a report goes: <run>/report for one run, else report/ beside the runs' common parent."""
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


def runs_under(roots):
    """Every run folder (one with trials.jsonl) directly in the folders ``roots``, each once."""
    found, seen = [], set()
    for root in roots:
        if not os.path.isdir(root):
            continue
        for d in sorted(os.listdir(root)):
            path = os.path.join(root, d)
            if os.path.isfile(os.path.join(path, "trials.jsonl")) and os.path.realpath(path) not in seen:
                seen.add(os.path.realpath(path))
                found.append(path)
    return found


def existing_report(run_dir):
    """The page a run's own report wrote (``<run>/report/<run name>.html``, as the optimizer writes it), or
    its report's index, or None."""
    folder = os.path.join(run_dir, "report")
    for page in (_page_name(os.path.basename(os.path.normpath(run_dir)), set()), "index.html"):
        if os.path.isfile(os.path.join(folder, page)):
            return os.path.join(folder, page)
    return None


def write_report(paths, out_dir=None, robot_file=None, k=DEFAULT_TOP_K, min_distance=DEFAULT_MIN_DISTANCE,
                 n_points=DEFAULT_PD_POINTS, n_samples=DEFAULT_PD_SAMPLES, with_model=True, runs_root=None,
                 pd_dims=DEFAULT_PD_DIMS, landmarks=None):
    """Report on the runs among ``paths`` (run folders or folders of runs); returns a ReportResult.

    A run that cannot be read is listed in ``errors`` (and on the index
    page); the others are still reported. The index lists every run under
    ``runs_root`` (default: the folders that hold the reported runs), linked
    to its page here or to the report in its own folder. ``pd_dims``: the
    dimensions the partial dependence draws; ``landmarks``: see
    report_faces.FaceCropper.
    """
    try:
        run_dirs = discover_runs(paths)
    except RunFolderError as e:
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
                        n_samples=n_samples, with_model=with_model, links=links, pd_dims=pd_dims,
                        landmarks=landmarks)
        with open(os.path.join(out_dir, run_pages[r.path]), "w", encoding="utf-8") as f:
            f.write(text)
    for e, page in emotion_pages.items():
        with open(os.path.join(out_dir, page), "w", encoding="utf-8") as f:
            f.write(emotion_page(e, by_emotion[e], run_pages))
    if runs_root and not os.path.isdir(runs_root):
        raise ReportError("runs root %s: no such folder" % runs_root)
    roots = [runs_root] if runs_root else sorted({os.path.dirname(os.path.abspath(d)) for d in run_dirs})
    listed, hrefs, unread = list(runs), dict(run_pages), []
    reported = {os.path.realpath(d) for d in run_dirs}
    for d in runs_under(roots):
        if os.path.realpath(d) in reported:
            continue
        try:
            listed.append(read_run(d))
        except ReportError as e:
            unread.append("%s: %s" % (d, e))
            continue
        page = existing_report(d)
        if page:
            hrefs[listed[-1].path] = os.path.relpath(page, out_dir)
    index = os.path.join(out_dir, "index.html")
    with open(index, "w", encoding="utf-8") as f:
        f.write(index_page(listed, hrefs, emotion_pages, errors, roots, unread))
    return ReportResult(out_dir=out_dir, index=index,
                        run_pages={p: os.path.join(out_dir, n) for p, n in run_pages.items()},
                        emotion_pages={e: os.path.join(out_dir, n) for e, n in emotion_pages.items()},
                        notes={r.name: list(r.notes) for r in runs}, errors=errors, unread=unread)


def build_parser():
    """`rosrun borfeo report`'s command line."""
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
    p.add_argument("--pd-dims", type=int, default=DEFAULT_PD_DIMS,
                   help="dimensions the partial dependence draws, those of the largest effect "
                        "(default %d)" % DEFAULT_PD_DIMS)
    p.add_argument("--no-model", action="store_true", help="skip rebuilding the GP (faster)")
    p.add_argument("--runs-root", help="the folder whose runs the index lists (default: the folder(s) that "
                                       "hold the reported runs)")
    return p


def main(argv=None):
    """``report`` command line; returns the exit status (2: a run could not be read)."""
    args = build_parser().parse_args(argv)
    try:
        res = write_report(args.runs, args.out, robot_file=args.robot, k=args.k, min_distance=args.min_distance,
                           n_points=args.pd_points, n_samples=args.pd_samples, with_model=not args.no_model,
                           runs_root=args.runs_root, pd_dims=args.pd_dims)
    except ReportError as e:
        print("error: %s" % e, file=sys.stderr)
        return 2
    for name, notes in res.notes.items():
        for n in notes:
            print("note: %s: %s" % (name, n), file=sys.stderr)
    for e in res.errors:
        print("error: %s" % e, file=sys.stderr)
    for e in res.unread:
        print("note: not in the index: %s" % e, file=sys.stderr)
    print("%d run page(s), %d emotion page(s) -> %s" % (len(res.run_pages), len(res.emotion_pages), res.index))
    return 2 if res.errors else 0
