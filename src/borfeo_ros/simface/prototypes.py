"""Render the expression library's prototypes side by side, and score them.

The realism check of the simulated face: neutral, the six
`prototype_<emotion>` poses and their `_open` variants as one picture, and
(when a scorer is available: `borfeo_ros.scoring.make_backend`) each
image's emotion probabilities, to compare with the neutral face's.
"""

import argparse
import os
import sys

import cv2
import numpy as np

from ..emotions import EMOTIONS
from ..robot.expressions import ExpressionLibrary
from ..robot.robot_file import load_robot, package_dir

PROTOTYPE_EMOTIONS = [e for e in EMOTIONS if e != "neutral"]


def prototype_names(library):
    """Neutral and the prototypes (and their _open variants) the library has, in emotion order."""
    names = ["neutral"]
    known = set(library.names())
    for e in PROTOTYPE_EMOTIONS:
        for n in ("prototype_" + e, "prototype_%s_open" % e):
            if n in known:
                names.append(n)
    return names


def render_all(renderer, library, names, seed=0):
    """{name: rendered image} of the library's poses `names`."""
    return {n: renderer.render(library.get(n), seed=seed) for n in names}


def contact_sheet(images, names, columns=7, crop=None, scale=0.5):
    """One picture: each image cropped (x0, y0, x1, y1), scaled, labelled."""
    tiles = []
    for n in names:
        im = images[n]
        if crop:
            x0, y0, x1, y1 = crop
            im = im[y0:y1, x0:x1]
        im = cv2.resize(im, None, fx=scale, fy=scale, interpolation=cv2.INTER_AREA)
        bar = np.full((18, im.shape[1], 3), 255, np.uint8)
        label = n.replace("prototype_", "")
        cv2.putText(bar, label, (4, 13), cv2.FONT_HERSHEY_SIMPLEX, 0.42, (0, 0, 0), 1, cv2.LINE_AA)
        tiles.append(np.vstack([bar, im]))
    blank = np.full_like(tiles[0], 255)
    while len(tiles) % columns:
        tiles.append(blank)
    rows = [np.hstack(tiles[i:i + columns]) for i in range(0, len(tiles), columns)]
    return np.vstack(rows)


def sheet_order(names):
    """neutral + closed-mouth prototypes on the first row, open variants below."""
    closed = [n for n in names if not n.endswith("_open")]
    opened = [n for n in names if n.endswith("_open")]
    return closed, ["neutral"] + opened if opened else []


def face_crop(renderer, margin=0.45):
    """(x0, y0, x1, y1): a square around the face's landmarks, `margin` wider each side, within the image."""
    lm = renderer.face.landmarks[:, :2]
    lo, hi = lm.min(axis=0), lm.max(axis=0)
    c = (lo + hi) / 2.0
    half = (hi - lo).max() * (0.5 + margin)
    x0, y0 = int(max(0, c[0] - half)), int(max(0, c[1] - half))
    x1 = int(min(renderer.width, c[0] + half))
    y1 = int(min(renderer.height, c[1] + half))
    return x0, y0, x1, y1


class Scores:
    """Mean (and sd) of the 7 probabilities over several frames of one pose."""

    def __init__(self, results):
        found = [r for r in results if r.face_found]
        self.face_found = len(found) == len(results)
        arr = np.array([r.scores for r in found]) if found else np.full((1, len(EMOTIONS)), np.nan)
        self.scores = arr.mean(axis=0)
        self.sd = arr.std(axis=0)
        self.n = len(results)


def score_all(frames, backend_name="minixception"):
    """{name: Scores} for {name: [frames]}; raises the scorer's error when it cannot run."""
    from ..scoring import make_backend
    backend = make_backend(backend_name)
    return {n: Scores([backend.score(im) for im in ims]) for n, ims in frames.items()}, backend


def scores_table(results, names):
    """Markdown table of the mean probabilities per pose (target emotion in bold)."""
    head = "| pose | face | " + " | ".join(EMOTIONS) + " | own emotion minus neutral's |"
    sep = "|" + "---|" * (len(EMOTIONS) + 3)
    lines = [head, sep]
    base = results.get("neutral")
    for n in names:
        r = results[n]
        own = ""
        target = n.replace("prototype_", "").replace("_open", "")
        cells = []
        for i, e in enumerate(EMOTIONS):
            v = float(r.scores[i])
            cells.append(("**%.3f**" % v) if e == target and n != "neutral" else "%.3f" % v)
        if n != "neutral" and base is not None and target in EMOTIONS:
            k = EMOTIONS.index(target)
            delta = float(r.scores[k]) - float(base.scores[k])
            own = "%+.3f (sd %.3f) %s" % (delta, float(r.sd[k]), "higher" if delta > 0 else "NOT higher")
        lines.append("| %s | %s | %s | %s |" % (n, "yes" if r.face_found else "no", " | ".join(cells), own))
    return "\n".join(lines)


def main(argv=None):
    """`render_prototypes`: the prototypes' contact sheet, and their scores when a scorer is available."""
    from .renderer import FaceRenderer
    root = package_dir()
    parser = argparse.ArgumentParser(prog="render_prototypes", description=__doc__.split("\n\n")[0])
    parser.add_argument("--robot", default=os.path.join(root, "config", "nikola.yaml"))
    parser.add_argument("--expressions", default=os.path.join(root, "config", "expressions.yaml"))
    parser.add_argument("--face", default=None, help="face file (default config/<robot>_face.yaml)")
    parser.add_argument("--out", default=os.path.join(root, "docs", "images", "simface_prototypes.png"))
    parser.add_argument("--frames", default=None, help="also write each frame here (folder)")
    parser.add_argument("--score", default="minixception", help="scoring backend, or 'none'")
    parser.add_argument("--seed", type=int, default=0, help="seed of the pictured frames")
    parser.add_argument("--seeds", type=int, default=5, help="frames scored per pose (camera-like variation)")
    parser.add_argument("--noise", type=float, default=2.0, help="sensor noise of the scored frames")
    parser.add_argument("--lighting-jitter", type=float, default=0.3)
    parser.add_argument("--head-motion", type=float, default=0.3)
    args = parser.parse_args(argv)

    robot = load_robot(args.robot)
    library = ExpressionLibrary(robot, args.expressions)
    renderer = FaceRenderer(robot, args.face)
    names = prototype_names(library)
    images = render_all(renderer, library, names, args.seed)
    crop = face_crop(renderer)
    closed, opened = sheet_order(names)
    sheet = contact_sheet(images, closed, columns=len(closed), crop=crop)
    if opened:
        sheet = np.vstack([sheet, contact_sheet(images, opened, columns=len(closed), crop=crop)])
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    cv2.imwrite(args.out, sheet)
    print("wrote %s" % args.out)
    if args.frames:
        os.makedirs(args.frames, exist_ok=True)
        for n, im in images.items():
            cv2.imwrite(os.path.join(args.frames, n + ".png"), im)
    if args.score.lower() == "none":
        return 0
    camera = FaceRenderer(robot, args.face, noise=args.noise, lighting_jitter=args.lighting_jitter,
                          head_motion=args.head_motion)
    frames = {n: [camera.render(library.get(n), seed=1000 + k) for k in range(args.seeds)] for n in names}
    try:
        results, backend = score_all(frames, args.score)
    except ImportError as e:
        print("scoring skipped: the scorer is not available yet (%s)" % e, file=sys.stderr)
        return 0
    except Exception as e:   # BackendUnavailable and the like: say why, keep the picture
        print("scoring skipped: %s: %s" % (type(e).__name__, e), file=sys.stderr)
        return 0
    print("\nscorer: %s %s; mean of %d frames per pose (noise %.1f, lighting jitter %.1f, head motion %.1f)"
          % (getattr(backend, "name", args.score), getattr(backend, "version", ""), args.seeds, args.noise,
             args.lighting_jitter, args.head_motion))
    print(scores_table(results, names))
    return 0
