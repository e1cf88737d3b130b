"""Prototype photos of a rating study: finding them in a folder and scoring them. No ROS here."""

import csv
import os
from typing import Dict, Mapping

from borfeo_ros.analysis.run_folders import RunFolderError as StimulusExportError
from borfeo_ros.analysis.studies.scores import seven_scores
from borfeo_ros.emotions import EMOTIONS

IMAGE_EXTS = (".png", ".jpg", ".jpeg")


def find_prototypes(folder):
    """Prototype images of a folder: ``<emotion>_<variant>.png`` or ``<emotion>/<variant>.png``.

    ``render_prototypes --frames`` names are read too: ``prototype_<emotion>.png``
    is variant ``closed``, ``prototype_<emotion>_open.png`` variant ``open``.

    Returns {emotion: {variant: {"image": path, "machine_score": float or None}}};
    machine scores come from an optional ``scores.csv`` (target, variant,
    machine_score) in the folder.  Other files are ignored.
    """
    if not os.path.isdir(folder):
        raise StimulusExportError("%s: prototype folder not found" % folder)
    protos: Dict[str, Dict[str, dict]] = {}

    def add(emotion, variant, path):
        if variant in protos.setdefault(emotion, {}):
            raise StimulusExportError("%s: prototype %s/%s given twice (also %s)"
                                      % (path, emotion, variant, protos[emotion][variant]["image"]))
        protos[emotion][variant] = {"image": path, "machine_score": None}

    for entry in sorted(os.listdir(folder)):
        p = os.path.join(folder, entry)
        stem, ext = os.path.splitext(entry)
        if os.path.isdir(p) and entry.lower() in EMOTIONS:
            for f in sorted(os.listdir(p)):
                s, e = os.path.splitext(f)
                if e.lower() in IMAGE_EXTS:
                    add(entry.lower(), s, os.path.join(p, f))
        elif ext.lower() in IMAGE_EXTS and stem.lower().startswith("prototype_"):
            # render_prototypes --frames: prototype_<emotion>.png (closed), prototype_<emotion>_open.png
            rest = stem[len("prototype_"):]
            emo, _, variant = rest.partition("_")
            if emo.lower() in EMOTIONS:
                add(emo.lower(), variant or "closed", p)
        elif ext.lower() in IMAGE_EXTS and "_" in stem and stem.split("_", 1)[0].lower() in EMOTIONS:
            emo, variant = stem.split("_", 1)
            add(emo.lower(), variant, p)
    scores_path = os.path.join(folder, "scores.csv")
    if os.path.exists(scores_path):
        with open(scores_path, newline="", encoding="utf-8-sig") as f:
            reader = csv.DictReader(f)
            need = {"target", "variant", "machine_score"}
            if not need <= set(reader.fieldnames or ()):
                raise StimulusExportError("%s: line 1: needs columns target, variant, machine_score" % scores_path)
            for row in reader:
                emo, var = row["target"].strip().lower(), row["variant"].strip()
                if emo not in protos or var not in protos[emo]:
                    raise StimulusExportError("%s: line %d: no prototype image %s/%s"
                                              % (scores_path, reader.line_num, emo, var))
                try:
                    protos[emo][var]["machine_score"] = float(row["machine_score"])
                except ValueError:
                    raise StimulusExportError("%s: line %d, column 'machine_score': %r is not a number"
                                              % (scores_path, reader.line_num, row["machine_score"])) from None
    if not protos:
        raise StimulusExportError("%s: no prototype images (<emotion>_<variant>.png, <emotion>/<variant>.png or "
                                  "prototype_<emotion>[_open].png)" % folder)
    return protos


def _normalize_prototypes(prototypes):
    if prototypes is None:
        return {}
    if isinstance(prototypes, (str, os.PathLike)):
        return find_prototypes(prototypes)
    out = {}
    for emo, variants in prototypes.items():
        e = str(emo).strip().lower()
        if e not in EMOTIONS:
            raise StimulusExportError("prototypes: unknown emotion %r; expected one of %s" % (emo, ", ".join(EMOTIONS)))
        out[e] = {}
        for var, spec in variants.items():
            if isinstance(spec, Mapping):
                out[e][str(var)] = {"image": spec["image"], "machine_score": spec.get("machine_score")}
            else:
                out[e][str(var)] = {"image": spec, "machine_score": None}
    return out


def _read_image(path, what):
    import cv2
    img = cv2.imread(os.fspath(path), cv2.IMREAD_COLOR)
    if img is None:
        raise StimulusExportError("%s: cannot read image %s" % (what, path))
    return img


def score_prototypes(protos, score):
    """Fill each prototype's ``scores`` (7 floats, NaN without a face) and ``machine_score`` with ``score``.

    ``score``: callable BGR image -> a scorer's answer (see
    :func:`analysis.studies.scores.seven_scores`).  Returns notes (faces not found).
    """
    notes = []
    for emo in sorted(protos):
        for var, spec in sorted(protos[emo].items()):
            try:
                vals, face = seven_scores(score(_read_image(spec["image"], "prototype %s/%s" % (emo, var))))
            except ValueError as e:
                raise StimulusExportError("prototype %s/%s: %s" % (emo, var, e)) from None
            if not face:
                notes.append("prototype %s/%s: the scorer found no face; no machine score" % (emo, var))
                vals = [float("nan")] * len(EMOTIONS)
            spec["scores"] = dict(zip(EMOTIONS, vals))
            spec["machine_score"] = spec["scores"][emo] if face else None
    return notes
