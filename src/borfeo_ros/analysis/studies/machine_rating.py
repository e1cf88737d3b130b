"""Machine rating of prototype vs optimized expressions (the paper's Py-Feat rating figure).

For each emotion the human-coded prototype (``prototype_<emotion>`` from the
expression library, optionally also ``prototype_<emotion>_open``) and the
best expression of every given run (best.yaml, else its best trial) are
rendered (or their images loaded), scored with one scorer, and the target
emotion's score is compared: grouped bars (PNG), a long table (CSV, all
seven scores per image) and a Markdown summary.

    machine_rating runs/ --out machine_rating/ [--open] [--backend minixception]
                   [--image-source render|run] [--emotions sadness,fear]

The renderer and the scorer are injected as callables, so tests need no
face model:

    render(values) -> BGR uint8 image
    score(bgr)     -> 7 scores in EMOTIONS order (a sequence, a {label: p}
                      mapping, or an object with .scores and .face_found
                      such as scoring.EmotionResult)

The defaults are the simulated face (``simface.FaceRenderer(robot).render(values,
seed=0)``) and ``scoring.make_backend(<the runs' scorer backend>)``. No ROS here.
"""

import argparse
import os
import sys
from dataclasses import dataclass, field
from typing import Callable, List, Optional

import numpy as np
import pandas as pd
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from borfeo_ros.analysis.reports.report import ReportError, best_trial, read_run, resolve_robot_file
from borfeo_ros.analysis.run_folders import RunFolderError, discover_runs
from borfeo_ros.analysis.studies.scores import SCORE_COLUMNS, seven_scores
from borfeo_ros.emotions import EMOTIONS
from borfeo_ros.run.trial_record import prototype_trial

CONDITIONS = ("prototype", "borfeo")
IMAGE_SOURCES = ("render", "run")
BAR_STYLE = {   # column -> (colour, hatch, legend)
    "prototype": ("#8c8c8c", "", "prototype"),
    "prototype_open": ("#c7c7c7", "//", "prototype, mouth open"),
    "borfeo": ("#1f77b4", "", "BORFEO (optimized)"),
}
COLUMNS = ["emotion", "condition", "variant", "source", "trial_index", "target_score", "face_found"] + \
    SCORE_COLUMNS + ["image"]


class MachineRatingError(ValueError):
    """Unusable input (runs, library, renderer or scorer output); the message says which."""


@dataclass
class Item:
    """One image to score."""
    emotion: str
    condition: str                  # prototype | borfeo
    variant: str                    # closed | open | <run name>
    source: str                     # expression name, or run folder
    values: Optional[List[int]] = None
    image_path: Optional[str] = None   # load this image instead of rendering `values`
    trial_index: Optional[int] = None


@dataclass
class MachineRatingResult:
    """A machine rating: the scores per image, the summary per emotion, and the files written."""
    table: pd.DataFrame             # one row per scored image (COLUMNS)
    summary: pd.DataFrame           # emotion x column (prototype, prototype_open, borfeo, ...)
    csv: Optional[str] = None
    markdown: Optional[str] = None
    figure: Optional[str] = None
    notes: List[str] = field(default_factory=list)


def normalize_scores(result):
    """(7 floats in EMOTIONS order, face_found) from what a scorer returned."""
    try:
        return seven_scores(result)
    except ValueError as e:
        raise MachineRatingError(str(e)) from None


def _prototype_name(emotion, variant):
    if emotion == "neutral":
        return "neutral"
    return "prototype_%s" % emotion + ("_open" if variant == "open" else "")


def collect_items(runs=(), library=None, emotions=None, include_open=False, image_source="render",
                  prototype_images=None):
    """(items, notes): the prototypes and each run's best, per emotion.

    ``runs``: :class:`report.RunData` objects. ``library``: an
    ExpressionLibrary (prototypes' values). ``prototype_images``: optional
    {emotion: {variant: path}} of photos to score instead of rendering the
    prototype ("closed"/"open" are the library's variants).
    ``image_source="run"`` scores the images saved in the runs (the best
    trial's, and the prototype seed trial's when there is one).
    """
    if image_source not in IMAGE_SOURCES:
        raise MachineRatingError("image_source must be one of %s, got %r" % (", ".join(IMAGE_SOURCES), image_source))
    notes = []
    runs = list(runs)
    if emotions is None:
        emotions = [e for e in EMOTIONS if any(r.emotion == e for r in runs)]
        if not emotions:
            emotions = [e for e in EMOTIONS if e != "neutral"]
    emotions = [e for e in EMOTIONS if e in set(emotions)]
    prototype_images = prototype_images or {}
    items = []
    for emo in emotions:
        variants = ["closed", "open"] if include_open and emo != "neutral" else ["closed"]
        emo_runs = [r for r in runs if r.emotion == emo]
        for var in variants:
            name = _prototype_name(emo, var)
            photo = (prototype_images.get(emo) or {}).get(var)
            if photo:
                items.append(Item(emo, "prototype", var, photo, image_path=photo))
                continue
            if image_source == "run" and var == "closed":
                seeded = [(r, prototype_trial(r.trials)) for r in emo_runs]
                seeded = [(r, t) for r, t in seeded if t is not None and t.get("image")]
                if seeded:
                    r, t = seeded[0]
                    items.append(Item(emo, "prototype", var, r.path, values=t.get("values"),
                                      image_path=os.path.join(r.path, t["image"]), trial_index=int(t["index"])))
                    continue
                notes.append("%s: no run has a prototype seed trial with an image; rendering %s" % (emo, name))
            if library is None:
                raise MachineRatingError("%s: no expression library to take %s from" % (emo, name))
            try:
                values = library.get(name)
            except KeyError:
                notes.append("%s: the expression library has no %s; skipped" % (emo, name))
                continue
            items.append(Item(emo, "prototype", var, name, values=values))
        for r in emo_runs:
            t = best_trial(r)
            values = None
            index = None
            if r.best and r.best.get("values") is not None and r.best.get("emotion", emo) == emo:
                values = [int(v) for v in r.best["values"]]
                index = r.best.get("index")
            if t is not None and values is None:
                values, index = [int(v) for v in t["values"]], t["index"]
            if values is None:
                notes.append("%s: no successful trial and no best.yaml; skipped" % r.name)
                continue
            item = Item(emo, "borfeo", r.name, r.path, values=values,
                        trial_index=int(index) if index is not None else None)
            if image_source == "run":
                shown = {int(x["index"]): x for x in r.trials}.get(item.trial_index) if item.trial_index is not None \
                    else None
                img = (shown or {}).get("image") or (r.best or {}).get("image")
                if img:
                    item.image_path = os.path.join(r.path, img)
                else:
                    notes.append("%s: best trial has no image; rendering its values" % r.name)
            items.append(item)
        if not emo_runs and runs:
            notes.append("%s: no run of this emotion" % emo)
    return items, notes


def _load(path):
    import cv2
    img = cv2.imread(path, cv2.IMREAD_COLOR)
    if img is None:
        raise MachineRatingError("cannot read image %s" % path)
    return img


def rate_items(items, render: Optional[Callable], score: Callable, image_dir=None):
    """The long table: one row per item with its seven scores and the target score."""
    rows = []
    for n, it in enumerate(items):
        if it.image_path:
            bgr = _load(it.image_path)
        else:
            if render is None:
                raise MachineRatingError("%s %s %s: no renderer and no image" % (it.emotion, it.condition, it.variant))
            bgr = render(list(it.values))
        bgr = np.asarray(bgr)
        if bgr.ndim != 3 or bgr.shape[2] != 3:
            raise MachineRatingError("%s %s %s: the image has shape %s, expected HxWx3 BGR"
                                     % (it.emotion, it.condition, it.variant, bgr.shape))
        scores, face = normalize_scores(score(bgr))
        saved = None
        if image_dir:
            import cv2
            os.makedirs(image_dir, exist_ok=True)
            safe = "".join(c if c.isalnum() or c in "-_" else "_" for c in it.variant)
            saved = os.path.join(image_dir, "%02d_%s_%s_%s.png" % (n, it.emotion, it.condition, safe))
            cv2.imwrite(saved, bgr.astype(np.uint8))
        row = dict(emotion=it.emotion, condition=it.condition, variant=it.variant, source=it.source,
                   trial_index=it.trial_index, target_score=scores[EMOTIONS.index(it.emotion)] if face else np.nan,
                   face_found=face, image=saved or it.image_path or "")
        row.update({c: (s if face else np.nan) for c, s in zip(SCORE_COLUMNS, scores)})
        rows.append(row)
    table = pd.DataFrame(rows, columns=COLUMNS)
    table["trial_index"] = table["trial_index"].astype("Int64")
    return table


def _column(row):
    if row["condition"] == "prototype":
        return "prototype" if row["variant"] == "closed" else "prototype_" + str(row["variant"])
    return "borfeo"


def summarize(table):
    """emotion x column: the target score (BORFEO: mean over runs), n_borfeo, the best prototype, the difference.

    Columns: prototype, prototype_open (and other variants), borfeo, ...,
    n_borfeo, best_prototype (the higher of the target's prototype scores)
    and borfeo_minus_best_prototype.
    """
    t = table.assign(column=table.apply(_column, axis=1))
    cols = [c for c in BAR_STYLE if c in set(t["column"])] + sorted(set(t["column"]) - set(BAR_STYLE))
    emotions = [e for e in EMOTIONS if e in set(t["emotion"])]
    s = t.pivot_table(index="emotion", columns="column", values="target_score", aggfunc="mean", dropna=False)
    s = s.reindex(index=emotions, columns=cols)
    s.columns.name = None
    s["n_borfeo"] = t[t["condition"] == "borfeo"].groupby("emotion").size().reindex(emotions).fillna(0).astype(int)
    protos = [c for c in cols if c.startswith("prototype")]
    if protos:
        # BORFEO is compared with the better of the target's prototypes (sadness: the open one can win)
        s["best_prototype"] = s[protos].max(axis=1, skipna=True)
        if "borfeo" in s:
            s["borfeo_minus_best_prototype"] = s["borfeo"] - s["best_prototype"]
    return s


def plot_rating(table, path, scorer_label="machine", title=None):
    """Grouped bars: target-emotion score per emotion, prototype(s) vs BORFEO (dots: single runs)."""
    t = table.assign(column=table.apply(_column, axis=1))
    emotions = [e for e in EMOTIONS if e in set(t["emotion"])]
    cols = [c for c in BAR_STYLE if c in set(t["column"])]
    fig = Figure(figsize=(max(5.0, 1.25 * len(emotions) + 1.8) + 2.2, 4.0))
    ax = fig.add_subplot(111)
    x = np.arange(len(emotions))
    width = 0.8 / max(1, len(cols))
    for k, col in enumerate(cols):
        color, hatch, label = BAR_STYLE[col]
        off = (k - (len(cols) - 1) / 2.0) * width
        means = []
        for i, e in enumerate(emotions):
            v = t[(t["emotion"] == e) & (t["column"] == col)]["target_score"].to_numpy(float)
            means.append(np.nanmean(v) if np.isfinite(v).any() else np.nan)
            if len(v) > 1:
                ax.scatter(np.full(len(v), i + off), v, s=12, color="black", zorder=3)
        ax.bar(x + off, np.nan_to_num(means), width, color=color, hatch=hatch, edgecolor="black",
               linewidth=0.5, label=label + (" (mean; dots: runs)" if col == "borfeo" and
                                             (t["column"] == "borfeo").groupby(t["emotion"]).sum().max() > 1
                                             else ""))
        for xi, m in zip(x + off, means):
            if np.isfinite(m):
                ax.text(xi, m + 0.01, "%.2f" % m, ha="center", va="bottom", fontsize=7)
    ax.set_xticks(x)
    ax.set_xticklabels(emotions, rotation=20)
    ax.set_ylim(0, 1.05)
    ax.set_ylabel("score of the target emotion")
    ax.set_title(title or "Machine rating (%s): prototype vs optimized" % scorer_label, fontsize=10)
    ax.legend(frameon=False, fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    FigureCanvasAgg(fig)
    fig.savefig(path, dpi=120)
    return path


def markdown_table(summary, scorer_label=""):
    """The summary as a Markdown table, one row per emotion."""
    cols = [c for c in summary.columns if c != "n_borfeo"]
    head = ["emotion"] + [c.replace("_", " ") for c in cols] + ["BORFEO runs"]
    lines = []
    if scorer_label:
        lines += ["Target-emotion score (%s)." % scorer_label, ""]
    lines += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for e, row in summary.iterrows():
        cells = [e] + [("%+.3f" if c.startswith("borfeo_minus") else "%.3f") % row[c]
                       if pd.notna(row[c]) else "\u2013" for c in cols] + [str(int(row["n_borfeo"]))]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def machine_rating(runs=(), out_dir=None, render=None, score=None, library=None, emotions=None,
                   include_open=False, image_source="render", prototype_images=None, scorer_label="machine",
                   save_images=True):
    """Rate prototypes vs the runs' bests; writes machine_rating.{csv,md,png} (+ images/) into ``out_dir``.

    ``runs`` are run folders (or folders of runs) or RunData objects.
    ``render`` / ``score`` are the callables described in the module doc.
    """
    if score is None:
        raise MachineRatingError("no scorer given")
    notes = []
    dirs = [r for r in runs if isinstance(r, (str, os.PathLike))]
    loaded = [r for r in runs if not isinstance(r, (str, os.PathLike))]
    if dirs:
        try:
            loaded += [read_run(d) for d in discover_runs(dirs, emotion_runs=True)]
        except (RunFolderError, ReportError) as e:
            raise MachineRatingError(str(e)) from None
    for r in loaded:
        notes.extend("%s: %s" % (r.name, n) for n in r.notes)
    items, more = collect_items(loaded, library, emotions, include_open, image_source, prototype_images)
    notes.extend(more)
    if not items:
        raise MachineRatingError("nothing to rate")
    table = rate_items(items, render, score,
                       image_dir=os.path.join(out_dir, "images") if out_dir and save_images else None)
    for row in table.itertuples():
        if not row.face_found:
            notes.append("%s %s %s: the scorer found no face" % (row.emotion, row.condition, row.variant))
    summary = summarize(table)
    res = MachineRatingResult(table=table, summary=summary, notes=notes)
    if out_dir:
        os.makedirs(out_dir, exist_ok=True)
        res.csv = os.path.join(out_dir, "machine_rating.csv")
        table.to_csv(res.csv, index=False)
        res.markdown = os.path.join(out_dir, "machine_rating.md")
        with open(res.markdown, "w") as f:
            f.write("# Machine rating: prototype vs optimized\n\n")
            f.write(markdown_table(summary, scorer_label))
            if notes:
                f.write("\nNotes:\n\n" + "".join("- %s\n" % n for n in notes))
        res.figure = plot_rating(table, os.path.join(out_dir, "machine_rating.png"), scorer_label)
    return res


# --------------------------------------------------------------------------
# Default renderer and scorer (the simulated face, the scoring backends)
# --------------------------------------------------------------------------

def default_renderer(robot, seed=0):
    """A pose -> image function: the simulated face."""
    from borfeo_ros.simface import FaceRenderer
    face = FaceRenderer(robot)
    return lambda values: face.render(values, seed=seed)


def default_scorer(backend="minixception"):
    """(score callable, label "backend version")."""
    from borfeo_ros.scoring import make_backend
    b = make_backend(backend)
    return (lambda bgr: b.score(bgr)), ("%s %s" % (getattr(b, "name", backend) or backend,
                                                  getattr(b, "version", "") or "")).strip()


def _runs_scorer(runs):
    names = {str((r.meta.get("scorer") or {}).get("backend")) for r in runs
             if isinstance(r.meta.get("scorer"), dict) and (r.meta.get("scorer") or {}).get("backend")}
    return names


def build_parser():
    """`rosrun borfeo machine_rating`'s command line."""
    p = argparse.ArgumentParser(
        prog="machine_rating",
        description="Score the human-coded prototypes and the runs' best expressions with one scorer and "
                    "compare the target-emotion scores (grouped bars, CSV, Markdown).")
    p.add_argument("runs", nargs="*", help="run folders or folders of runs (none: prototypes only)")
    p.add_argument("-o", "--out", required=True, help="output folder")
    p.add_argument("--emotions", help="comma-separated emotions (default: those of the runs)")
    p.add_argument("--open", action="store_true", default=True,
                   help="also the mouth-open prototypes (prototype_<e>_open; the default)")
    p.add_argument("--closed-only", dest="open", action="store_false",
                   help="only the mouth-closed prototypes")
    p.add_argument("--backend", help="scoring backend (default: the runs' scorer, else minixception)")
    p.add_argument("--image-source", choices=IMAGE_SOURCES, default="render",
                   help="render: render every expression with the simulated face (default); run: score the "
                        "images saved in the runs (prototype: its seed trial's image)")
    p.add_argument("--prototypes", help="folder of prototype photos <emotion>_<closed|open>.png to score "
                                        "instead of rendering the prototypes")
    p.add_argument("--robot", help="robot file (default: the runs', else config/nikola.yaml)")
    p.add_argument("--expressions", help="expression file (default: config/expressions.yaml next to the robot "
                                         "file)")
    p.add_argument("--render-seed", type=int, default=0)
    return p


def main(argv=None):
    """``machine_rating`` command line; returns the exit status (2: unusable input)."""
    args = build_parser().parse_args(argv)
    try:
        from borfeo_ros.robot.expressions import ExpressionLibrary
        from borfeo_ros.robot.robot_file import default_robot_file, load_robot
        runs = [read_run(d) for d in discover_runs(args.runs, emotion_runs=True)] if args.runs else []
        robot_file = args.robot
        if robot_file is None:
            for r in runs:
                robot_file, _ = resolve_robot_file(r.meta, r.path)
                if robot_file:
                    break
        robot = load_robot(robot_file or default_robot_file())
        expr = args.expressions or os.path.join(os.path.dirname(robot.source), "expressions.yaml")
        library = ExpressionLibrary(robot, expr)
        backends = _runs_scorer(runs)
        if args.backend:
            backend = args.backend
        elif len(backends) == 1:
            backend = backends.pop()
        else:
            if len(backends) > 1:
                print("note: runs used different scorers (%s); using minixception" % ", ".join(sorted(backends)),
                      file=sys.stderr)
            backend = "minixception"
        score, label = default_scorer(backend)
        render = default_renderer(robot, args.render_seed)
        protos = None
        if args.prototypes:
            from borfeo_ros.analysis.studies.prototype_photos import find_prototypes
            protos = {e: {v: spec["image"] for v, spec in vs.items()}
                      for e, vs in find_prototypes(args.prototypes).items()}
        emotions = [e.strip().lower() for e in args.emotions.split(",") if e.strip()] if args.emotions else None
        if emotions:
            unknown = [e for e in emotions if e not in EMOTIONS]
            if unknown:
                raise MachineRatingError("unknown emotion(s) %s; expected %s"
                                         % (", ".join(unknown), ", ".join(EMOTIONS)))
        res = machine_rating(runs, args.out, render=render, score=score, library=library, emotions=emotions,
                             include_open=args.open, image_source=args.image_source, prototype_images=protos,
                             scorer_label=label)
    except (MachineRatingError, ReportError, RunFolderError, ValueError, OSError, RuntimeError) as e:
        print("error: %s" % e, file=sys.stderr)
        return 2
    for n in res.notes:
        print("note: %s" % n, file=sys.stderr)
    print(markdown_table(res.summary, label), end="")
    print("-> %s, %s, %s" % (res.csv, res.markdown, res.figure))
    return 0
