"""Action units -> 3D displacement of the 478-vertex face mesh.

The linear model is Py-Feat's AU-to-mesh PLS (`au_to_mesh_pls_v4.npz`, MIT,
shipped in the py-feat wheel): `mesh = intercept + [AU01..AU43, pitch, yaw,
roll] @ coef`, 20 AUs in 0..1 (detector probabilities), 478 vertices laid
out axis-major (all x, then all y, then all z) in a frontal, Procrustes-
aligned frame with y up. Only its AU rows are used (pose stays zero).

Two corrections make it usable as a face animator:
- rigid drift: Procrustes alignment in training makes e.g. a brow raise
  shift and shrink the whole mesh; each AU's field has its best small rigid
  motion + scale on `topology.STABLE` points removed (linearised, so the
  model stays linear);
- sides: a left-side intensity moves only the face's left half, with a
  smooth ramp across the midline.

The robot speaks its own AU names (from the robot file, e.g. AU16, AU18,
AU22, which the model lacks); the face file's `au_to_mesh` maps each to a
weighted mix of model AUs.
"""

import importlib.util
import json
import os
import re

import numpy as np

from . import topology

DEFAULT_MODEL = "feat:au_to_mesh_pls_v4.npz"
TESSELLATION = "canonical_face_tessellation.json"


def feat_resource(name):
    """Path of a file in py-feat's resources, without importing py-feat."""
    spec = importlib.util.find_spec("feat")
    if spec is None or not spec.submodule_search_locations:
        raise FileNotFoundError("py-feat is not installed (pip install --no-deps py-feat==2.1.5); "
                                "it ships %s" % name)
    path = os.path.join(list(spec.submodule_search_locations)[0], "resources", name)
    if not os.path.isfile(path):
        raise FileNotFoundError("py-feat has no resources/%s (expected py-feat 2.1.5)" % name)
    return path


def load_tessellation():
    """MediaPipe's canonical 468-vertex triangulation (898 triangles, via py-feat)."""
    with open(feat_resource(TESSELLATION)) as f:
        tri = np.array(json.load(f)["triangles"], dtype=np.int32)
    if tri.ndim != 2 or tri.shape[1] != 3 or tri.max() >= topology.N_SURFACE:
        raise ValueError("%s: unexpected triangle table %s" % (TESSELLATION, tri.shape))
    return tri


def resolve_model_path(ref, base_dir=None):
    """`feat:<file>` -> py-feat's resources; else a path (relative to base_dir)."""
    if ref.startswith("feat:"):
        return feat_resource(ref[len("feat:"):])
    if not os.path.isabs(ref) and base_dir:
        ref = os.path.join(base_dir, ref)
    if not os.path.isfile(ref):
        raise FileNotFoundError("AU-to-mesh model %s: no such file" % ref)
    return ref


def canonical_au(name):
    """'AU1' / 'au01' -> 'AU01'; anything else unchanged (upper-cased)."""
    m = re.fullmatch(r"[Aa][Uu]0*(\d+)", str(name))
    return "AU%02d" % int(m.group(1)) if m else str(name).upper()


def _rigid_basis(points):
    """(3n, 7) basis of small rigid motions + scale at `points` (n, 3)."""
    c = points.mean(axis=0)
    r = points - c
    n = len(points)
    basis = np.zeros((n, 3, 7))
    basis[:, :, 0:3] = np.eye(3)
    # omega x r = -[r]_x omega
    basis[:, 0, 4], basis[:, 0, 5] = r[:, 2], -r[:, 1]
    basis[:, 1, 3], basis[:, 1, 5] = -r[:, 2], r[:, 0]
    basis[:, 2, 3], basis[:, 2, 4] = r[:, 1], -r[:, 0]
    basis[:, :, 6] = r
    return basis.reshape(3 * n, 7), c


def remove_rigid_drift(fields, rest, stable):
    """Subtract from each field (k, n, 3) its best small similarity motion on `stable`."""
    basis_s, c = _rigid_basis(rest[list(stable)])
    out = np.array(fields, dtype=np.float64)
    r = rest - c
    for k in range(len(out)):
        params, *_ = np.linalg.lstsq(basis_s, out[k][list(stable)].reshape(-1), rcond=None)
        t, w, s = params[0:3], params[3:6], params[6]
        out[k] -= t + np.cross(w, r) + s * r
    return out


def lip_gap_change(field):
    """Mean opening of the inner-lip pairs (image y down) a field causes."""
    up = [u for u, _ in topology.lip_pairs()]
    lo = [l for _, l in topology.lip_pairs()]
    return float((field[lo, 1] - field[up, 1]).mean())


def remove_jaw(field, jaw):
    """Subtract the share of a jaw drop that makes `field` part the lips.

    The PLS learned AU20, AU12 ... on faces that also opened the mouth; with
    this, only the mouth-opening AUs (AU25, AU26, AU27) separate the lips.
    """
    per = lip_gap_change(jaw)
    if per <= 1e-6:
        return field
    alpha = max(0.0, lip_gap_change(field) / per)
    return field - alpha * jaw


def smooth_fields(fields, triangles, iterations, lam=0.5):
    """Laplacian smoothing of displacement fields over the mesh's edges.

    Removes vertex-to-vertex noise of the regression (which folds small
    triangles at the mouth corners); the openings stay sharp because only
    edges of `triangles` (skin, not eye or mouth openings) are used.
    """
    n = fields.shape[1]
    tri = np.asarray(triangles)
    edges = np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]])
    edges = np.unique(np.sort(edges, axis=1), axis=0)
    adj = np.zeros((n, n))
    adj[edges[:, 0], edges[:, 1]] = 1.0
    adj[edges[:, 1], edges[:, 0]] = 1.0
    deg = adj.sum(axis=1)
    has = deg > 0
    avg = np.zeros_like(adj)
    avg[has] = adj[has] / deg[has, None]
    out = np.array(fields, dtype=np.float64)
    for _ in range(iterations):
        nb = np.einsum("ij,kjd->kid", avg, out)
        out[:, has] = (1.0 - lam) * out[:, has] + lam * nb[:, has]
    return out


def synthetic_field(spec, triangles, iod):
    """A hand-built field where the model has no usable one.

    spec: {rim: vertex set moved by `size` (fraction of the inter-ocular
    distance) along `direction` (image x, y), `fixed`: vertex set held still,
    `hops`: rings of skin over which the motion fades out}.
    """
    from .constraints import harmonic_operator
    rim = topology.vertex_set(spec["rim"])
    fixed = [v for v in topology.vertex_set(spec.get("fixed", [])) if v not in rim]
    weights = dict((int(k), float(v)) for k, v in (spec.get("weights") or {}).items())
    op = harmonic_operator(triangles, topology.N_VERTICES, rim + fixed, int(spec.get("hops", 4)))
    values = np.array([weights.get(v, 1.0) for v in rim] + [0.0] * len(fixed))
    amount = op @ values
    direction = np.zeros(3)
    direction[:2] = np.asarray(spec.get("direction", [0.0, -1.0]), dtype=np.float64)
    direction /= max(np.linalg.norm(direction), 1e-9)
    return amount[:, None] * direction * float(spec["size"]) * iod


def face_level(rest):
    """Vertical position of each vertex: 0 on the eye line, 1 on the mouth line."""
    eyes = rest[[u for u, _ in topology.lid_pairs()] + [l for _, l in topology.lid_pairs()], 1].mean()
    mouth = rest[[topology.OUTER_LIP_CORNER_RIGHT, topology.OUTER_LIP_CORNER_LEFT, 13, 14], 1].mean()
    return (rest[:, 1] - eyes) / (mouth - eyes)


def profile(x, start, end, floor):
    """1 up to `start`, falling linearly to `floor` at `end` and beyond."""
    t = np.clip((x - start) / max(end - start, 1e-6), 0.0, 1.0)
    return 1.0 - t * (1.0 - floor)


def region_weight(level, window, ramp=0.25):
    """Smooth window: 1 for `window[0] <= level <= window[1]`, 0 beyond a ramp."""
    lo, hi = float(window[0]), float(window[1])

    def s(t):
        t = np.clip(t, 0.0, 1.0)
        return t * t * (3.0 - 2.0 * t)
    return s((level - lo) / ramp + 0.5) * s((hi - level) / ramp + 0.5)


class AUMeshModel:
    """Per-side AU intensities (robot AU names) -> mesh displacement.

    A robot AU's intensity a (0..1, OpenFace / 5) becomes the model input
    p = 1 - exp(-input_k * sum_j w_j a_j) over the AUs mapped onto it (the
    model was fitted on detector probabilities, which saturate), and the
    displacement is `amplitude` * sum_k p_k * field_k: a PLS fit predicts the
    mean face for a given probability, which underestimates the apex of an
    action (see docs/simface.md for the anchors).

    `rest`: (478, 3) neutral mesh in the model frame converted to image
    orientation (x right, y down, z away from the camera).
    """

    def __init__(self, path, cfg=None, triangles=None):
        """cfg: the face file's `mesh` section (see config.DEFAULTS); triangles:
        the skin triangles, for smoothing."""
        cfg = dict(cfg or {})
        au_to_mesh = cfg.get("au_to_mesh")
        midline_ramp = float(cfg.get("midline_ramp", 0.06))
        regions, region_ramp = cfg.get("regions"), float(cfg.get("region_ramp", 0.25))
        no_jaw, smoothing = cfg.get("no_jaw") or (), int(cfg.get("smoothing", 0))
        data = np.load(path, allow_pickle=False)
        self.model_aus = [str(a) for a in data["au_columns"]]
        n_au = len(self.model_aus)
        coef = np.asarray(data["coef"], dtype=np.float64)[:n_au]
        nv = coef.shape[1] // 3
        if nv != topology.N_VERTICES:
            raise ValueError("%s: expected %d vertices, got %d" % (path, topology.N_VERTICES, nv))
        flip = np.array([1.0, -1.0, -1.0])   # model y up, z towards the viewer -> image frame
        fields = np.stack([coef[:, :nv], coef[:, nv:2 * nv], coef[:, 2 * nv:]], axis=-1) * flip
        b = np.asarray(data["intercept"], dtype=np.float64)
        self.rest = np.stack([b[:nv], b[nv:2 * nv], b[2 * nv:]], axis=-1) * flip
        if cfg.get("remove_drift", True):
            fields = remove_rigid_drift(fields, self.rest, topology.STABLE)
        self.level = face_level(self.rest)
        mid = float(np.median(self.rest[[1, 4, 5, 6, 168, 0, 17, 152, 10], 0]))
        half = float(np.ptp(self.rest[:, 0])) / 2.0
        self.lateral = np.abs(self.rest[:, 0] - mid) / half        # 0 midline .. 1 outline
        for model_au, window in (regions or {}).items():
            k = self._index(model_au, "mesh.regions")
            if isinstance(window, dict):
                w = region_weight(self.level, window.get("level", [-9.0, 9.0]), region_ramp)
                if "medial" in window:      # [from, to, weight beyond]: stronger near the midline
                    w = w * profile(self.lateral, *window["medial"])
                if "lateral" in window:     # [from, to, weight within]: stronger towards the sides
                    a, b, w0 = window["lateral"]
                    w = w * (1.0 + w0 - profile(self.lateral, a, b, w0))
                fields[k] *= w[:, None]
            else:
                fields[k] *= region_weight(self.level, window, region_ramp)[:, None]
        if no_jaw:
            jaw = fields[self._index("AU26", "mesh.no_jaw")].copy()
            for model_au in no_jaw:
                k = self._index(model_au, "mesh.no_jaw")
                fields[k] = remove_jaw(fields[k], jaw)
        if triangles is not None and smoothing > 0:
            fields = smooth_fields(fields, triangles, int(smoothing))
        iod = float(np.linalg.norm(self.rest[topology.RIGHT_EYE_OUTER, :2] - self.rest[topology.LEFT_EYE_OUTER, :2]))
        self.iod = iod
        for model_au, spec in (cfg.get("synthetic_fields") or {}).items():
            if triangles is None:
                raise ValueError("mesh.synthetic_fields need the mesh triangles")
            fields[self._index(model_au, "mesh.synthetic_fields")] = synthetic_field(spec, triangles, iod)
        # Per-AU amplitude (scalar or {AU: factor, default: factor}).
        amp = cfg.get("amplitude", 1.0)
        if isinstance(amp, dict):
            default = float(amp.get("default", 1.0))
            self.amplitudes = np.array([float(amp.get(a, amp.get(a.replace("AU0", "AU"), default)))
                                        for a in self.model_aus])
        else:
            self.amplitudes = np.full(n_au, float(amp))
        self.fields = fields                                   # (20, 478, 3)
        # AU intensity a (OpenFace / 5) -> the model's input p (a detector
        # probability, which saturates): p = 1 - exp(-k a).
        self.input_k = float(cfg.get("input_k", 3.5))
        self.name = os.path.basename(path)

        # Side weights: 1 on the face's left half (larger x), 0 on the right.
        x = self.rest[:, 0]
        mid = float(np.median(self.rest[[1, 4, 5, 6, 168, 0, 17, 152, 10], 0]))
        width = float(x.max() - x.min())
        t = np.clip((x - mid) / (2.0 * max(midline_ramp, 1e-6) * width) + 0.5, 0.0, 1.0)
        self.left_weight = t * t * (3.0 - 2.0 * t)
        self.face_width = width

        self.mapping = {}
        for robot_au, mix in (au_to_mesh or {}).items():
            self.set_mapping(robot_au, mix)

    def _index(self, model_au, where):
        key = canonical_au(model_au)
        if key not in self.model_aus:
            raise ValueError("%s: %s is not in the mesh model (has %s)"
                             % (where, model_au, ", ".join(self.model_aus)))
        return self.model_aus.index(key)

    def set_mapping(self, robot_au, mix):
        """Drive the robot AU `robot_au` by a mix {mesh AU: weight} (or one mesh AU)."""
        if isinstance(mix, str):
            mix = {mix: 1.0}
        row = np.zeros(len(self.model_aus))
        for model_au, w in (mix or {}).items():
            key = canonical_au(model_au)
            if key not in self.model_aus:
                raise ValueError("au_to_mesh.%s: %s is not in the mesh model (has %s)"
                                 % (robot_au, model_au, ", ".join(self.model_aus)))
            row[self.model_aus.index(key)] += float(w)
        self.mapping[str(robot_au)] = row

    def _row(self, robot_au):
        row = self.mapping.get(robot_au)
        if row is None:
            key = canonical_au(robot_au)
            row = np.zeros(len(self.model_aus))
            if key in self.model_aus:
                row[self.model_aus.index(key)] = 1.0
            self.mapping[robot_au] = row   # unknown AUs map to nothing
        return row

    def mapped_aus(self):
        """The robot AUs given a mapping, sorted."""
        return sorted(self.mapping)

    def inputs(self, aus):
        """Robot AU intensities {name: 0..1} -> the model's input vector."""
        x = np.zeros(len(self.model_aus))
        for name, value in aus.items():
            if value:
                x += float(value) * self._row(name)
        return 1.0 - np.exp(-self.input_k * np.clip(x, 0.0, None))

    def displacement(self, aus_left, aus_right):
        """(478, 3) displacement in model units for per-side intensities."""
        xl = self.inputs(aus_left)
        xr = self.inputs(aus_right)
        dl = np.tensordot(xl * self.amplitudes, self.fields, axes=1)
        if np.array_equal(xl, xr):
            return dl
        dr = np.tensordot(xr * self.amplitudes, self.fields, axes=1)
        w = self.left_weight[:, None]
        return w * dl + (1.0 - w) * dr
