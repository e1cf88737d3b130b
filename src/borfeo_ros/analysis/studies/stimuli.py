"""Export a rating-study stimulus set from optimizer runs and prototype photos.

For every target emotion the exporter takes the ``k`` best mutually
dissimilar BORFEO expressions of the run(s) of that emotion
(:func:`select_dissimilar`) plus the given prototype photos (human-coded
expressions, e.g. mouth closed and open), copies the images under neutral
names (``stim_001.png`` ... in a seeded random order, so a rater cannot guess
the condition from the name or the order of names), and writes

* ``manifest.csv``: the key (stimulus -> condition, target, source run,
  trial index, machine score, original image) -- keep it from the raters;
* ``orders.csv``: a seeded random presentation order per participant;
* ``questionnaire.csv``: one row per stimulus x rated emotion, with the 1..7
  scale, for a survey tool to import;
* ``export.yaml``: parameters, runs and every note (skipped lines, trials
  without images, emotions with fewer than k stimuli);
* with ``--mode pairwise`` also ``pairs.csv``: each participant's pairs of
  stimuli of one emotion (:func:`pair_study.write_pair_design`).

Run directory (written by the optimizer)::

    runs/<emotion>_<YYYYmmdd-HHMMSS>/
      run.yaml        emotion, robot {name, file, sha256}, scorer {backend, version}, seed, ...
      trials.jsonl    one JSON trial per line (index, phase, values, scores, objective, status, image, ...)
      images/trial_0000.png
      best.yaml       (not used here)

No ROS here.
"""

import argparse
import hashlib
import json
import os
import shutil
import sys
from dataclasses import dataclass
from typing import Dict, List

import numpy as np
import pandas as pd
import yaml

from borfeo_ros.analysis.face_crop import CROP_MODES, FaceCropError, align_face
from borfeo_ros.analysis.face_crop import DEFAULT_SIZE as DEFAULT_CROP_SIZE

# Reading runs, the study design and the prototype photos have their own modules;
# their names stay reachable as stimuli.<name>.
from borfeo_ros.analysis.run_folders import Run, RunFolderError, discover_runs, load_run  # noqa: F401
from borfeo_ros.analysis.studies.pair_study import PAIRS_FILE, write_pair_design
from borfeo_ros.analysis.studies.prototype_photos import (  # noqa: F401
    IMAGE_EXTS,
    _normalize_prototypes,
    _read_image,
    find_prototypes,
    score_prototypes,
)
from borfeo_ros.analysis.studies.ratings_io import RatingsFileError
from borfeo_ros.analysis.studies.scores import SCORE_COLUMNS
from borfeo_ros.analysis.studies.study_design import (  # noqa: F401
    DEFAULT_PARTICIPANTS,
    QUESTION_ADJECTIVES,
    SCALE_MAX_LABEL,
    SCALE_MIN_LABEL,
    participant_ids,
    presentation_orders,
    questionnaire,
)
from borfeo_ros.emotions import EMOTIONS
from borfeo_ros.run.trial_record import DEFAULT_MIN_DISTANCE, finite_number, is_ok, select_dissimilar  # noqa: F401

# An unusable run, prototype or output folder; the message names file, line and key.
StimulusExportError = RunFolderError

DEFAULT_K = 3
DEFAULT_PHASES = ("initial", "model")
OUTPUT_FILES = ("manifest.csv", "orders.csv", "questionnaire.csv", "export.yaml", PAIRS_FILE)


# --------------------------------------------------------------------------
# Selection
# --------------------------------------------------------------------------

# select_dissimilar and finite_number live with the trial record (trial_record).


# --------------------------------------------------------------------------
# Reading runs
# --------------------------------------------------------------------------


# --------------------------------------------------------------------------
# Prototypes
# --------------------------------------------------------------------------


# --------------------------------------------------------------------------
# Export
# --------------------------------------------------------------------------

@dataclass
class ExportResult:
    """What an export wrote: the folder, the manifest (the key), the orders, the questionnaire."""
    out_dir: str
    manifest: pd.DataFrame
    orders: pd.DataFrame
    questionnaire: pd.DataFrame
    notes: List[str]


def file_sha256(path):
    """Hex SHA-256 of a file's bytes."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 16), b""):
            h.update(chunk)
    return h.hexdigest()


def _robot_key(meta):
    robot = meta.get("robot") or {}
    if not isinstance(robot, dict):
        return (str(robot), None)
    return (robot.get("name"), robot.get("sha256"))


def _n_run_trials(run):
    """Trials the optimizer ran (warm-start seed trials count; a skipped half-written line does not)."""
    return len(run.trials)


def export_stimuli(runs, out_dir, prototypes=None, k=DEFAULT_K, min_distance=DEFAULT_MIN_DISTANCE,
                   n_participants=DEFAULT_PARTICIPANTS, seed=0, phases=DEFAULT_PHASES, emotions=None,
                   overwrite=False, allow_mixed_robots=False, min_trials=0, min_score=None, crop="frame",
                   crop_size=DEFAULT_CROP_SIZE, score=None, scorer_label=None, landmarks=None):
    """Export a stimulus set; returns an :class:`ExportResult`.

    ``runs``: run folders or folders of runs (several runs of one emotion are
    pooled).  ``prototypes``: {emotion: {variant: image_path or {"image":
    path, "machine_score": x}}} or a folder (see :func:`find_prototypes`);
    when given, every emotion of the runs needs prototypes (prototypes of
    emotions without runs are left out, noted).
    ``phases``: trial phases eligible as BORFEO stimuli (default initial and
    model; "seed" trials are warm-start points, not optimizer output).
    ``emotions``: restrict to these.  ``out_dir`` must be empty or new
    unless ``overwrite``.  Runs of different robots (name/sha256 in run.yaml)
    are an error unless ``allow_mixed_robots``.

    ``min_trials``: runs with fewer trials are left out (noted).
    ``min_score``: a trial is eligible only if its target score
    (``scores[target]``, else its objective) is at least this.
    ``crop``: "frame" copies the images as they are; "face" writes
    ``crop_size`` square face crops aligned on the eyes
    (:mod:`analysis.face_crop`; ``landmarks`` replaces its landmark finder).
    ``score``: callable BGR -> scores that computes the prototypes' machine
    scores (all seven; a ``scores.csv`` is then not needed and not read).
    """
    if crop not in CROP_MODES:
        raise StimulusExportError("crop must be one of %s, got %r" % (", ".join(CROP_MODES), crop))
    if int(min_trials) < 0:
        raise StimulusExportError("min_trials must be >= 0, got %r" % (min_trials,))
    if min_score is not None and not finite_number(min_score):
        raise StimulusExportError("min_score must be a number, got %r" % (min_score,))
    if isinstance(runs, (str, os.PathLike)):
        runs = [runs]
    run_dirs = discover_runs([os.fspath(r) for r in runs], emotion_runs=True)
    loaded = [load_run(d) for d in run_dirs]
    notes = [n for r in loaded for n in r.notes]
    if emotions is not None:
        emotions = [str(e).strip().lower() for e in emotions]
        bad = [e for e in emotions if e not in EMOTIONS]
        if bad:
            raise StimulusExportError("unknown emotion(s) %s; expected %s" % (", ".join(bad), ", ".join(EMOTIONS)))
        loaded = [r for r in loaded if r.emotion in emotions]
    short = [r for r in loaded if _n_run_trials(r) < int(min_trials)]
    for r in short:
        notes.append("%s: %d trials < min_trials %d; left out" % (r.name, _n_run_trials(r), int(min_trials)))
    loaded = [r for r in loaded if r not in short]
    if not loaded:
        raise StimulusExportError("no runs%s%s" % (" of %s" % ", ".join(emotions) if emotions else "",
                                                   " with at least %d trials" % int(min_trials) if short else ""))
    robots = {_robot_key(r.meta) for r in loaded}
    if len(robots) > 1:
        msg = "runs of different robots: %s" % "; ".join(
            "%s: %s" % (r.name, "/".join(str(x) for x in _robot_key(r.meta))) for r in loaded)
        if not allow_mixed_robots:
            raise StimulusExportError(msg + " (allow_mixed_robots / --allow-mixed-robots to export anyway)")
        notes.append(msg)
    scorers = {json.dumps(r.meta.get("scorer"), sort_keys=True, default=str) for r in loaded}
    if len(scorers) > 1:
        notes.append("runs used different scorers: %s" % "; ".join(
            "%s: %s" % (r.name, r.meta.get("scorer")) for r in loaded))

    by_emotion: Dict[str, List[Run]] = {}
    for r in loaded:
        by_emotion.setdefault(r.emotion, []).append(r)
    protos = _normalize_prototypes(prototypes)
    if emotions is not None:
        protos = {e: v for e, v in protos.items() if e in emotions}
    extra = [e for e in EMOTIONS if e in protos and e not in by_emotion]
    if protos and extra and set(by_emotion) <= set(protos):
        # e.g. render_prototypes renders all six: the runs say which emotions the study has
        notes.append("prototypes of %s left out: no runs of those emotions" % ", ".join(extra))
        protos = {e: v for e, v in protos.items() if e in by_emotion}
    if protos and set(protos) != set(by_emotion):
        raise StimulusExportError(
            "runs and prototypes must cover the same emotions; runs only: %s; prototypes only: %s%s"
            % (", ".join(e for e in EMOTIONS if e in by_emotion and e not in protos) or "-",
               ", ".join(e for e in EMOTIONS if e in protos and e not in by_emotion) or "-",
               "" if not short else " (left out as shorter than min_trials %d: %s)"
               % (int(min_trials), ", ".join(r.name for r in short))))
    if protos and score is not None:
        notes.extend(score_prototypes(protos, score))
    if not protos:
        notes.append("no prototypes given: exporting borfeo stimuli only")

    stimuli = []
    for emo in [e for e in EMOTIONS if e in by_emotion]:
        candidates, low = [], 0
        for r in by_emotion[emo]:
            for t in r.trials:
                if t.get("phase", "model") not in phases:
                    continue
                img = t.get("image")
                if t.get("status", "ok") == "ok" and finite_number(t.get("objective")):
                    if not img:
                        notes.append("%s: trial %s has no image; not eligible" % (r.name, t["index"]))
                        continue
                    if not os.path.isfile(os.path.join(r.path, img)):
                        notes.append("%s: trial %s: image %s missing; not eligible" % (r.name, t["index"], img))
                        continue
                if min_score is not None and finite_number(t.get("objective")):
                    ts = (t.get("scores") or {}).get(emo)
                    if float(ts if finite_number(ts) else t["objective"]) < float(min_score):
                        low += 1
                        continue
                candidates.append(dict(t, _run=r))
        if low:
            notes.append("%s: %d trials below min_score %g; not eligible" % (emo, low, float(min_score)))
        chosen = select_dissimilar(candidates, k, min_distance)
        if len(chosen) < k:
            notes.append("%s: only %d of %d stimuli at min_distance %g (%d eligible trials)"
                         % (emo, len(chosen), k, min_distance,
                            sum(1 for t in candidates if is_ok(t))))
        for rank, t in enumerate(chosen, 1):
            r = t["_run"]
            scores = t.get("scores") or {}
            score = scores.get(emo)
            if not finite_number(score):
                notes.append("%s: trial %s has no score for %s" % (r.name, t["index"], emo))
            stimuli.append(dict(condition="borfeo", target=emo, variant="rank%d" % rank, source_run=r.name,
                                trial_index=int(t["index"]),
                                machine_score=float(score) if finite_number(score) else None,
                                objective=float(t["objective"]),
                                original_image=os.path.abspath(os.path.join(r.path, t["image"])),
                                **_score_cells(scores)))
        for var in sorted(protos.get(emo, {})):
            spec = protos[emo][var]
            img = os.fspath(spec["image"])
            if not os.path.isfile(img):
                raise StimulusExportError("prototype %s/%s: image %s not found" % (emo, var, img))
            ms = spec.get("machine_score")
            stimuli.append(dict(condition="prototype", target=emo, variant=var, source_run="", trial_index=None,
                                machine_score=float(ms) if finite_number(ms) else None, objective=None,
                                original_image=os.path.abspath(img), **_score_cells(spec.get("scores"))))
    if not stimuli:
        raise StimulusExportError("no stimuli: no eligible trials in %s" % ", ".join(r.name for r in loaded))

    # Neutral names in a seeded random order.
    perm = np.random.default_rng(np.random.SeedSequence([int(seed), 0])).permutation(len(stimuli))
    width = max(3, len(str(len(stimuli))))
    for number, i in enumerate(perm, 1):
        s = stimuli[i]
        ext = ".png" if crop == "face" else (os.path.splitext(s["original_image"])[1].lower() or ".png")
        s["stimulus"] = "stim_%0*d" % (width, number)
        s["image"] = "stimuli/%s%s" % (s["stimulus"], ext)

    if os.path.exists(out_dir) and not os.path.isdir(out_dir):
        raise StimulusExportError("%s exists and is not a folder" % out_dir)
    if os.path.isdir(out_dir) and os.listdir(out_dir):
        if not overwrite:
            raise StimulusExportError("%s is not empty (overwrite=True / --overwrite to replace it)" % out_dir)
        if not os.path.isfile(os.path.join(out_dir, "export.yaml")):
            raise StimulusExportError("%s is not empty and not an earlier export (no export.yaml); "
                                      "refusing to overwrite it" % out_dir)
        shutil.rmtree(os.path.join(out_dir, "stimuli"), ignore_errors=True)
        for f in OUTPUT_FILES:
            if os.path.isfile(os.path.join(out_dir, f)):
                os.remove(os.path.join(out_dir, f))
    os.makedirs(os.path.join(out_dir, "stimuli"), exist_ok=True)
    for s in stimuli:
        dst = os.path.join(out_dir, s["image"])
        if crop == "face":
            _write_face_crop(s, dst, crop_size, landmarks)
        else:
            shutil.copyfile(s["original_image"], dst)
        s["image_sha256"] = file_sha256(dst)

    cols = ["stimulus", "image", "condition", "target", "variant", "source_run", "trial_index", "machine_score",
            "objective", "original_image", "image_sha256"] + SCORE_COLUMNS
    manifest = pd.DataFrame(stimuli)[cols].sort_values("stimulus").reset_index(drop=True)
    manifest["trial_index"] = manifest["trial_index"].astype("Int64")
    orders = presentation_orders(manifest["stimulus"].tolist(), n_participants, seed)
    quest = questionnaire(manifest)
    manifest.to_csv(os.path.join(out_dir, "manifest.csv"), index=False)
    orders.to_csv(os.path.join(out_dir, "orders.csv"), index=False)
    quest.to_csv(os.path.join(out_dir, "questionnaire.csv"), index=False)
    info = dict(
        seed=int(seed), k=int(k), min_distance=float(min_distance), phases=list(phases),
        min_trials=int(min_trials), min_score=None if min_score is None else float(min_score),
        crop=crop, crop_size=int(crop_size) if crop == "face" else None,
        prototype_scorer=scorer_label if score is not None and protos else None,
        n_participants=int(n_participants), participants=participant_ids(n_participants),
        n_stimuli=len(stimuli),
        counts={e: {c: int(((manifest["target"] == e) & (manifest["condition"] == c)).sum())
                    for c in ("prototype", "borfeo")} for e in EMOTIONS if e in set(manifest["target"])},
        runs=[dict(name=r.name, path=os.path.abspath(r.path), emotion=r.emotion, robot=r.meta.get("robot"),
                   scorer=r.meta.get("scorer"), n_trials=len(r.trials)) for r in loaded],
        notes=notes)
    with open(os.path.join(out_dir, "export.yaml"), "w") as f:
        yaml.safe_dump(info, f, sort_keys=False, default_flow_style=False)
    return ExportResult(out_dir=out_dir, manifest=manifest, orders=orders, questionnaire=quest, notes=notes)


def _score_cells(scores):
    """score_<emotion> columns from a {emotion: p} mapping (NaN where unknown)."""
    scores = scores or {}
    return {c: float(scores[e]) if finite_number(scores.get(e)) else float("nan")
            for c, e in zip(SCORE_COLUMNS, EMOTIONS)}


def _write_face_crop(s, dst, size, landmarks):
    import cv2
    what = "%s (%s %s %s)" % (s["original_image"], s["condition"], s["target"], s["variant"])
    img = _read_image(s["original_image"], what)
    try:
        face = align_face(img, size=int(size), landmarks=landmarks)
    except FaceCropError as e:
        raise StimulusExportError("%s: cannot crop the face: %s (crop='frame' / --crop frame exports whole frames)"
                                  % (what, e)) from None
    except RuntimeError as e:   # the landmark model is not installed
        raise StimulusExportError("face crops need the face-mesh landmarks: %s "
                                  "(or crop='frame' / --crop frame)" % e) from None
    if not cv2.imwrite(dst, face):
        raise StimulusExportError("%s: cannot write" % dst)


def build_parser():
    """`rosrun borfeo export_stimuli`'s command line."""
    p = argparse.ArgumentParser(
        prog="export_stimuli",
        description="Export a rating-study stimulus set: the k best mutually dissimilar expressions per emotion "
                    "from optimizer runs plus prototype photos, under neutral names, with manifest (the key), "
                    "per-participant orders and a questionnaire layout.")
    p.add_argument("runs", nargs="+", help="run folders (runs/<emotion>_<stamp>) or folders of runs")
    p.add_argument("-o", "--out", required=True, help="output folder (new or empty)")
    p.add_argument("-p", "--prototypes", help="folder of prototype photos: <emotion>_<variant>.png or "
                                              "<emotion>/<variant>.png, optional scores.csv")
    p.add_argument("-k", type=int, default=DEFAULT_K, help="borfeo stimuli per emotion (default %d)" % DEFAULT_K)
    p.add_argument("--min-distance", type=float, default=DEFAULT_MIN_DISTANCE,
                   help="minimum Euclidean distance between chosen actuator vectors, actuator units "
                        "(default %g)" % DEFAULT_MIN_DISTANCE)
    p.add_argument("--participants", type=int, default=DEFAULT_PARTICIPANTS,
                   help="number of presentation orders (default %d)" % DEFAULT_PARTICIPANTS)
    p.add_argument("--seed", type=int, default=0, help="seed of names and orders (default 0)")
    p.add_argument("--emotions", help="comma-separated subset of emotions")
    p.add_argument("--include-seed", action="store_true", help="let 'seed'-phase trials be chosen too")
    p.add_argument("--overwrite", action="store_true", help="replace a non-empty output folder")
    p.add_argument("--allow-mixed-robots", action="store_true")
    p.add_argument("--min-trials", type=int, default=0,
                   help="leave out runs with fewer trials (default 0: keep all; a short run's best is rarely a "
                        "good stimulus)")
    p.add_argument("--min-score", type=float, default=None,
                   help="a trial is eligible only if its target score is at least this (default: no limit)")
    p.add_argument("--crop", choices=CROP_MODES, default="face",
                   help="face: square face crops, eyes at a fixed place (default); frame: the whole camera frames")
    p.add_argument("--crop-size", type=int, default=DEFAULT_CROP_SIZE,
                   help="side of the face crops in pixels (default %d)" % DEFAULT_CROP_SIZE)
    p.add_argument("--mode", choices=("likert", "pairwise"), default="likert",
                   help="pairwise: also write pairs.csv, each participant's pairs of stimuli of one emotion for "
                        "rating_study --mode pairwise (a balanced design, pairwise.pair_orders)")
    p.add_argument("--pairs-per-emotion", type=int, default=None,
                   help="pairwise: pairs per emotion and participant (default every pair once)")
    p.add_argument("--score", default=None,
                   help="scoring backend for the prototypes' machine scores (default: the runs' scorer, else "
                        "minixception); 'none' to read DIR/scores.csv instead")
    return p


def _cli_scorer(name, run_paths):
    """(score callable, label) of backend ``name``, or of the runs' own scorer when None."""
    if not name:
        backends = set()
        for d in discover_runs(run_paths, emotion_runs=True):
            meta = load_run(d).meta
            sc = meta.get("scorer")
            if isinstance(sc, dict) and sc.get("backend"):
                backends.add(str(sc["backend"]))
        name = backends.pop() if len(backends) == 1 else "minixception"
    from borfeo_ros.scoring import BackendUnavailable, make_backend
    try:
        backend = make_backend(name)
    except (BackendUnavailable, ValueError, ImportError) as e:
        raise StimulusExportError("scorer %r for the prototypes' machine scores: %s (--score none reads "
                                  "scores.csv instead)" % (name, e)) from None
    return backend.score, ("%s %s" % (getattr(backend, "name", name), getattr(backend, "version", ""))).strip()


def main(argv=None):
    """``export_stimuli`` command line; returns the exit status (2: unusable input)."""
    args = build_parser().parse_args(argv)
    phases = DEFAULT_PHASES + (("seed",) if args.include_seed else ())
    emotions = [e for e in args.emotions.split(",") if e.strip()] if args.emotions else None
    try:
        score, label = None, None
        if args.prototypes and (args.score or "").lower() != "none":
            score, label = _cli_scorer(args.score, args.runs)
        res = export_stimuli(args.runs, args.out, prototypes=args.prototypes, k=args.k,
                             min_distance=args.min_distance, n_participants=args.participants, seed=args.seed,
                             phases=phases, emotions=emotions, overwrite=args.overwrite,
                             allow_mixed_robots=args.allow_mixed_robots, min_trials=args.min_trials,
                             min_score=args.min_score, crop=args.crop, crop_size=args.crop_size, score=score,
                             scorer_label=label)
        if args.mode == "pairwise":
            pairs = write_pair_design(res.out_dir, n_participants=args.participants, seed=args.seed,
                                      pairs_per_group=args.pairs_per_emotion, overwrite=True)
    except (StimulusExportError, RatingsFileError) as e:
        print("error: %s" % e, file=sys.stderr)
        return 2
    for n in res.notes:
        print("note: %s" % n, file=sys.stderr)
    counts = res.manifest.groupby(["condition"]).size().to_dict()
    print("%d stimuli (%s) -> %s" % (len(res.manifest), ", ".join("%d %s" % (v, c) for c, v in counts.items()),
                                     res.out_dir))
    if args.mode == "pairwise":
        print("%d pairs for each of %d participants -> %s" % (
            pairs.groupby("participant").size().max(), pairs["participant"].nunique(),
            os.path.join(res.out_dir, PAIRS_FILE)))
    return 0
