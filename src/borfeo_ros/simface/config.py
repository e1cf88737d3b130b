"""The face file: how a robot's simulated face looks and responds.

`config/<robot>_face.yaml` (next to the robot file) holds everything the
simulated face knows about one robot: which base photo to warp, the
calibrated per-axis gains and response curve, and how the robot's AU names
map onto the AU-to-mesh model. Missing keys take the generic defaults
below, so a new robot renders (uncalibrated) from an empty face file.
"""

import copy
import os

import yaml

from ..robot.robot_file import package_dir
from . import eyelids, mouth

# Generic FACS knowledge, not about any robot: AUs the AU-to-mesh model has
# no row for, as mixes of the ones it has (see docs/simface.md).
GENERIC_AU_TO_MESH = {
    "AU16": {"AU26": 0.35, "AU25": 1.0, "AU20": 0.25},   # lower lip depressor
    "AU18": {"AU23": 1.0, "AU24": 0.3},                  # lip pucker: lips narrow, push forward
    "AU22": {"AU23": 0.8, "AU25": 1.0, "AU26": 0.15},    # lip funneler: narrow and parted
    "AU27": {"AU26": 1.0},                               # mouth stretch
    "AU45": {"AU43": 1.0},                               # blink
    "AU46": {"AU43": 0.6},                               # wink
}

# Where each model AU may move the face, in face units (0: the eye line,
# 1: the mouth line; brows are near -0.3, the chin near 1.7). The PLS model
# learned from spontaneous faces, where AUs co-occur (a smile's AU6 with
# AU12, surprise's AU5 with AU26); the windows keep each AU to the part of
# the face its muscles move (FACS), which removes that leakage.
UPPER, LOWER = [-9.0, 0.45], [0.55, 9.0]
# A window may also be {level: [...], medial: [from, to, floor]} (the field
# weakens from `from` to `to` of the half face width, to `floor`) or
# `lateral` (the reverse): the model's AU01 and AU02 both lift the whole
# brow, while FACS's AU1 lifts its inner and AU2 its outer part.
GENERIC_REGIONS = {
    "AU01": {"level": UPPER, "medial": [0.5, 0.85, 0.3]},
    "AU02": {"level": UPPER, "lateral": [0.5, 0.85, 0.4]}, "AU04": UPPER, "AU05": UPPER, "AU07": UPPER, "AU43": UPPER,
    "AU06": [-9.0, 0.75], "AU09": [-9.0, 1.0],
    "AU10": LOWER, "AU11": LOWER, "AU12": LOWER, "AU14": LOWER, "AU15": LOWER, "AU17": LOWER,
    "AU20": LOWER, "AU23": LOWER, "AU24": LOWER, "AU25": LOWER, "AU26": LOWER, "AU28": LOWER,
}

GENERIC_AMPLITUDE = {
    "default": 2.0,
    "AU01": 2.6,   # inner brow +3.5% IOD at p=1 -> apex ~9%
    "AU04": 1.8,   # brows -3.3% -> ~6%
    "AU05": 1.0,   # upper lid +4.2%: already about half the eye opening
    "AU07": 2.5,   # lower lid +1.0% -> ~2.5%
    "AU10": 1.0,   # the hand-built field below is apex-sized already
    "AU12": 2.0,   # mouth corners 6% -> ~12%
    "AU15": 2.5,   # corners down 2.4% -> ~6%
    "AU17": 1.0,   # chin +14.7%: already large
    "AU24": 1.0,   # lips press 8.7%
    "AU26": 1.6,   # lower lip down 15% -> ~25% (a relaxed jaw drop)
    "AU43": 2.0,   # upper lid down 5.4%, the eye opening is ~9.7%: p ~0.9 closes the eye
}

# The model's own AU10 barely moves the upper lip (0.3% IOD at p=1): a hand-
# built field lifts the upper lip by 7% IOD (the middle a little less than
# the sides), the lower lip held still, fading over 5 rings of skin.
GENERIC_SYNTHETIC = {
    "AU10": {"rim": "upper_lip", "fixed": "lower_lip", "size": 0.07, "direction": [0.0, -1.0],
             "hops": 5, "weights": {0: 0.75, 13: 0.75, 37: 0.85, 267: 0.85, 82: 0.8, 312: 0.8}},
}

DEFAULTS = {
    "robot": None,
    "base_face": "data/faces/grace_hopper",
    # True when the camera image is mirrored (the robot's left on the image left).
    "image_mirrored": False,
    "actuation": {
        "response": {"dead_zone": 0.05, "saturation": 0.95, "softness": 1.0},
        "default_gain": 0.5,
        "gains": {},
    },
    "mesh": {
        "model": "feat:au_to_mesh_pls_v4.npz",
        # AU intensity a (OpenFace / 5) -> the model's input, a detector
        # probability: p = 1 - exp(-input_k a) (OpenFace 1 ~ p 0.5, 3 ~ p 0.88).
        "input_k": 3.5,
        # PLS predicts the mean face at a probability, not the apex: per model
        # AU, the factor that makes p = 1 an apex-sized action (anchors, as
        # % of the inter-ocular distance, in docs/simface.md).
        "amplitude": GENERIC_AMPLITUDE,
        "synthetic_fields": GENERIC_SYNTHETIC,
        "midline_ramp": 0.06,
        "remove_drift": True,
        "au_to_mesh": GENERIC_AU_TO_MESH,
        "regions": GENERIC_REGIONS,
        "region_ramp": 0.25,
        # AUs whose learned field parts the lips: the jaw-drop share is removed.
        "no_jaw": ["AU12", "AU14", "AU15", "AU17", "AU20", "AU23", "AU24", "AU28"],
        "smoothing": 5,           # Laplacian smoothing passes over the mesh
    },
    "render": {
        "shading": 0.6,           # darkening of compressed skin, brightening of stretched
        "shading_blur": 0.035,    # shading smoothness, fraction of face width
        "ring_scale": 1.35,       # deformation fades out this far around the face
        "ring_follow": 0.35,      # ... the ring moving this fraction of the outline
        "mouth": dict(mouth.DEFAULTS),
        "eyelids": dict(eyelids.DEFAULTS),
        "head_motion_deg": 3.0,   # head_motion=1: rotation std (degrees)
        "head_motion_px": 4.0,    # ... translation std (pixels at 640 wide)
        "head_motion_scale": 0.012,
        "lighting_gain": 0.08,    # lighting_jitter=1: global gain std
        "lighting_bias": 6.0,     # ... offset std (levels)
        "lighting_gradient": 0.10,  # ... left-right / top-bottom gain slope std
        "lighting_colour": 0.03,  # ... per-channel gain std (white balance)
    },
}


def _merge(base, extra):
    out = copy.deepcopy(base)
    for k, v in (extra or {}).items():
        if isinstance(v, dict) and isinstance(out.get(k), dict) and k not in ("gains",):
            out[k] = _merge(out[k], v)
        else:
            out[k] = copy.deepcopy(v)
    return out


def default_face_file(robot):
    """The path of a robot's face file: config/<robot>_face.yaml."""
    return os.path.join(package_dir(), "config", "%s_face.yaml" % robot.name)


def resolve_path(path, relative_to=None):
    """Absolute path: as is, else under the package root, else next to the face file."""
    if os.path.isabs(path):
        return path
    candidates = [os.path.join(package_dir(), path)]
    if relative_to:
        candidates.insert(0, os.path.join(relative_to, path))
    for c in candidates:
        if os.path.exists(c):
            return os.path.abspath(c)
    return os.path.abspath(candidates[-1])


def load_face_config(source=None, robot=None):
    """The face configuration as a dict with every default filled in.

    source: a path, a dict, or None for `config/<robot.name>_face.yaml`.
    The dict gets `_source` (file or None) and `_base_dir` (to resolve paths).
    """
    path = None
    if source is None:
        if robot is None:
            raise ValueError("load_face_config: give a face file or a robot")
        path = default_face_file(robot)
        if not os.path.isfile(path):
            raise FileNotFoundError("no face file for robot %r: expected %s (pass face_config={} "
                                    "for an uncalibrated default face)" % (robot.name, path))
    elif isinstance(source, str):
        path = source
    if path is not None:
        try:
            with open(path) as f:
                data = yaml.safe_load(f) or {}
        except OSError as e:
            raise FileNotFoundError("face file %s: %s" % (path, e)) from None
        except yaml.YAMLError as e:
            raise ValueError("face file %s: not valid YAML: %s" % (path, e)) from None
        if not isinstance(data, dict):
            raise ValueError("face file %s: expected a mapping" % path)
    else:
        if not isinstance(source, dict):
            raise TypeError("face_config must be a path, a dict or None, got %r" % type(source).__name__)
        data = source
    cfg = _merge(DEFAULTS, data)
    # A face file names the AUs it maps; generic ones fill the rest.
    cfg["mesh"]["au_to_mesh"] = dict(GENERIC_AU_TO_MESH, **((data.get("mesh") or {}).get("au_to_mesh") or {}))
    if robot is not None and cfg.get("robot") not in (None, robot.name):
        raise ValueError("face file %s is for robot %r, not %r" % (path or "<dict>", cfg["robot"], robot.name))
    cfg["_source"] = os.path.abspath(path) if path else None
    cfg["_base_dir"] = os.path.dirname(os.path.abspath(path)) if path else None
    return cfg
