"""The simulated face: actuator values in, a photo of the face out.

    values --actuation--> per-side AU intensities --mesh_model--> 3D mesh
    displacement --alignment--> landmark displacement in the photo --warp-->
    the base photo deformed; then the mouth interior, lash lines, skin
    shading, and optional camera effects (lighting jitter, head motion, noise).

Everything robot-specific comes from the robot file and the face file.
"""

import cv2
import numpy as np

from . import eyelids, mouth, topology
from .actuation import ActuationModel, check_values
from .alignment import ModelToImage
from .base_face import BaseFace
from .config import load_face_config, resolve_path
from .constraints import OpeningConstraints
from .mesh_model import AUMeshModel, load_tessellation, resolve_model_path
from .warp import PiecewiseAffineWarp, outer_triangles

_NOISE_PAD = 32


class FaceRenderer:
    """Render a robot's simulated face for actuator vectors.

    noise: sensor noise std in 8-bit levels; lighting_jitter, head_motion:
    0 (off) .. 1 (a typical lab camera drifting between shots), scaled by the
    face file's `render.lighting_*` and `render.head_motion_*`. A render is
    deterministic for a seed; without one it draws from the renderer's own
    generator (seeded by `seed`).
    """

    def __init__(self, robot, face_config=None, width=640, height=480, noise=0.0,
                 lighting_jitter=0.0, head_motion=0.0, seed=None):
        self.robot = robot
        self.config = cfg = load_face_config(face_config, robot)
        self.width, self.height = int(width), int(height)
        if self.width < 64 or self.height < 48:
            raise ValueError("resolution %dx%d is too small" % (self.width, self.height))
        self.noise = float(noise)
        self.lighting_jitter = float(lighting_jitter)
        self.head_motion = float(head_motion)
        self._rng = np.random.default_rng(seed)
        self.mirrored = bool(cfg.get("image_mirrored", False))
        rcfg = cfg["render"]
        self.render_cfg = rcfg

        self.actuation = ActuationModel(robot, cfg["actuation"])
        face_tri = load_tessellation()
        is_eye, is_mouth = topology.opening_triangles(face_tri)
        skin = ~(is_eye | is_mouth)
        m = cfg["mesh"]
        self.mesh = AUMeshModel(resolve_model_path(m["model"], cfg["_base_dir"]), m, face_tri[skin])
        self.face = BaseFace(resolve_path(cfg["base_face"], cfg["_base_dir"]), self.width, self.height)
        lm = self.face.landmarks
        self.align = ModelToImage(self.mesh.rest, lm, topology.STABLE)
        self._frame_rot = np.array([[np.cos(-self.align.roll), -np.sin(-self.align.roll)],
                                    [np.sin(-self.align.roll), np.cos(-self.align.roll)]])

        # Mesh: 478 landmarks, then the fading ring, then fixed frame-border points.
        oval = list(topology.FACE_OVAL)
        ring, border, outer = outer_triangles(lm[oval, :2], self.width, self.height,
                                              rcfg["ring_scale"])
        n = topology.N_VERTICES
        self._ring_slice = slice(n, n + len(ring))
        remap = np.array(oval + list(range(n, n + len(ring) + len(border))), dtype=np.int32)
        outer = remap[outer]
        # Drawing order: later triangles win where a fold overlaps.
        tris = np.concatenate([outer, face_tri[is_mouth], face_tri[is_eye], face_tri[skin]])
        kind = np.concatenate([np.zeros(len(outer)), np.full(is_mouth.sum(), 1),
                               np.full(is_eye.sum(), 2), np.full(skin.sum(), 3)]).astype(int)
        self._kind = kind
        self._eye_tri = np.flatnonzero(kind == 2)
        self._mouth_tri = np.flatnonzero(kind == 1)
        self._skin_tri = kind == 3
        self.src_points = np.concatenate([lm[:, :2], ring, border])
        self.warper = PiecewiseAffineWarp(self.src_points, tris, self.width, self.height)

        self._upper = np.array([u for u, _ in topology.lid_pairs()])
        self._lower = np.array([l for _, l in topology.lid_pairs()])
        self._lip_up = np.array([u for u, _ in topology.lip_pairs()])
        self._lip_lo = np.array([l for _, l in topology.lip_pairs()])
        fr = self._face_frame(lm[:, :2])
        self.constraints = OpeningConstraints(face_tri[skin], fr)
        self._src_lid_gap = fr[self._lower, 1] - fr[self._upper, 1]
        self._src_lip_gap = fr[self._lip_lo, 1] - fr[self._lip_up, 1]
        self._mouth_ring = np.array(topology.inner_mouth_ring())
        self._eye_corners = {"R": (topology.RIGHT_EYE_OUTER, topology.RIGHT_EYE_INNER),
                             "L": (topology.LEFT_EYE_OUTER, topology.LEFT_EYE_INNER)}
        self.face_width_px = float(np.ptp(lm[oval, 0]))
        self._sample_colours()
        self._shade_smooth, self._shade_weight = self._shading_operator(tris, kind)
        self._noise_bank = None

    def _shading_operator(self, tris, kind):
        """Area-weighted neighbour averaging over skin triangles (sparse), and a
        weight fading shading out at the face outline."""
        from scipy import sparse
        n = len(tris)
        skin = np.flatnonzero(kind == 3)
        edge_owner = {}
        rows, cols = list(skin), list(skin)
        for t in skin:
            a, b, c = tris[t]
            for e in ((a, b), (b, c), (c, a)):
                key = (min(e), max(e))
                if key in edge_owner:
                    rows += [t, edge_owner[key]]
                    cols += [edge_owner[key], t]
                else:
                    edge_owner[key] = t
        area = self.warper.src_area
        w = area[cols]
        m = sparse.csr_matrix((w, (rows, cols)), shape=(n, n))
        norm = np.asarray(m.sum(axis=1)).ravel()
        norm[norm == 0] = 1.0
        m = sparse.diags(1.0 / norm) @ m
        oval = set(topology.FACE_OVAL)
        weight = np.array([0.0 if kind[i] != 3 else (0.3 if oval & set(tris[i]) else 1.0) for i in range(n)])
        return m.tocsr(), weight

    def _patch(self, xy, r=2):
        x, y = int(round(xy[0])), int(round(xy[1]))
        img = self.face.image
        p = img[max(0, y - r):y + r + 1, max(0, x - r):x + r + 1].reshape(-1, 3)
        return np.median(p, axis=0) if len(p) else np.array([128.0, 128.0, 128.0])

    def _sample_colours(self):
        """Skin under each eye (for closing lids) and iris colour/size, from the photo."""
        lm = self.face.landmarks[:, :2]
        self._lid_skin, self._iris = {}, {}
        for side, lower, cheek, iris in (("R", 145, 50, topology.RIGHT_IRIS),
                                         ("L", 374, 280, topology.LEFT_IRIS)):
            self._lid_skin[side] = self._patch((lm[lower] + lm[cheek]) / 2.0) * 0.85
            c = lm[iris[0]]
            r = float(np.linalg.norm(lm[iris[1]] - lm[iris[3]]) / 2.0)
            self._iris[side] = (float(c[0]), float(c[1]), r, self._patch(c, max(1, int(r / 3))))

    # ---- geometry -------------------------------------------------------
    def _face_frame(self, pts):
        """Rotate image points so the face is upright (y down the face)."""
        return pts @ self._frame_rot.T

    def action_units(self, values):
        """{"L": {AU: 0..1}, "R": {...}} for an actuator vector."""
        return self.actuation.action_units(check_values(self.robot, values), checked=True)

    def _displaced(self, v):
        aus = self.actuation.action_units(v, checked=True)
        left, right = aus["L"], aus["R"]
        if self.mirrored:
            left, right = right, left
        d2 = self.align.displacement(self.mesh.displacement(left, right))
        pts = self.face.landmarks[:, :2] + d2
        self._clamp(pts)
        return pts, aus

    def _clamp(self, pts):
        """Lids and lips may meet but not cross (see constraints.py)."""
        corr = self.constraints.correction(self._face_frame(pts))
        if corr.any():
            pts += corr @ self._frame_rot

    def landmarks(self, values):
        """(478, 2) image coordinates of the displaced face (no head motion)."""
        pts, _ = self._displaced(check_values(self.robot, values))
        return pts

    def _head_motion(self, pts, rng_draw):
        """Apply a small random similarity about the face centre to face points."""
        rc = self.render_cfg
        ang = np.radians(rc["head_motion_deg"]) * self.head_motion * rng_draw[0]
        scale = 1.0 + rc["head_motion_scale"] * self.head_motion * rng_draw[1]
        shift = rc["head_motion_px"] * self.head_motion * rng_draw[2:4] * (self.width / 640.0)
        c = self.face.landmarks[:, :2].mean(axis=0)
        rot = scale * np.array([[np.cos(ang), -np.sin(ang)], [np.sin(ang), np.cos(ang)]])
        return (pts - c) @ rot.T + c + shift

    def _all_points(self, face_pts, motion=None):
        pts = self.src_points.copy()
        if motion is not None:
            face_pts = self._head_motion(face_pts, motion)
        pts[:topology.N_VERTICES] = face_pts
        oval = list(topology.FACE_OVAL)
        moved = face_pts[oval] - self.src_points[oval]
        pts[self._ring_slice] += self.render_cfg["ring_follow"] * moved
        return pts

    # ---- rendering ------------------------------------------------------
    def _opening_sources(self, dst):
        """Source triangles for the openings: a closing lid covers the eye."""
        src = self.warper.src[self.warper.tri].copy()
        # The mouth opening carries no texture of its own (it is painted when
        # open): its triangles translate with the mouth corners, never squash.
        a, b = topology.MOUTH_CORNER_RIGHT, topology.MOUTH_CORNER_LEFT
        shift = ((dst[a] - self.warper.src[a]) + (dst[b] - self.warper.src[b])) / 2.0
        src[self._mouth_tri] = dst[self.warper.tri[self._mouth_tri]] - shift
        fr = self._face_frame(dst)
        dst_gap = fr[self._lower, 1] - fr[self._upper, 1]
        # The eyeball stays still with its socket (the mean motion of the eye
        # corners): lids slide over it, closing or opening.
        override = self.warper.src.copy()
        self._eye_shift = {}
        for side, (a, b) in self._eye_corners.items():
            shift = ((dst[a] - self.warper.src[a]) + (dst[b] - self.warper.src[b])) / 2.0
            self._eye_shift[side] = shift
            ring = list(topology.eye_ring(side))
            override[ring] = dst[ring] - shift
        eye = self._eye_tri
        src[eye] = override[self.warper.tri[eye]]
        return src, dst_gap

    def _shade(self, img):
        k = float(self.render_cfg["shading"])
        if k <= 0 or self.warper.last_idx is None:
            return
        (x0, y0, x1, y1), idx = self.warper.last_idx
        ratio = self.warper.last_area_ratio
        log_r = np.clip(np.log(np.maximum(ratio, 1e-3)), -0.6, 0.6)
        # Area-weighted average over neighbouring skin triangles: tiny ones
        # (the silhouette, the nose wings) fold easily and must not speckle.
        log_r = self._shade_smooth @ (self._shade_smooth @ log_r)
        f = 1.0 + k * log_r * self._shade_weight
        table = np.concatenate([[1.0], f]).astype(np.float32)
        fac = np.take(table, idx)
        st = self.warper.map_step
        ks = int(self.render_cfg["shading_blur"] * self.face_width_px / st) | 1
        if ks >= 3:
            fac = cv2.GaussianBlur(fac, (ks, ks), 0)
        w, h = x1 - x0, y1 - y0
        if st > 1:
            fac = cv2.resize(fac, (fac.shape[1] * st, fac.shape[0] * st), interpolation=cv2.INTER_LINEAR)[:h, :w]
        roi = img[y0:y1, x0:x1]
        img[y0:y1, x0:x1] = cv2.multiply(roi, cv2.merge([fac, fac, fac]), dtype=cv2.CV_8U)

    def _mouth(self, img, dst):
        mouth.paint_mouth(img, dst[self._mouth_ring], self._src_lip_gap, self.render_cfg["mouth"])

    def _lids(self, img, dst, dst_gap):
        n = len(topology.RIGHT_UPPER_LID)
        for k, side in enumerate(("R", "L")):
            sl = slice(k * n, (k + 1) * n)
            ring = list(topology.eye_ring(side))
            lid_now = dst[ring[:n + 2]]
            lid_rest = self.warper.src[ring[:n + 2]] + self._eye_shift[side]
            cx, cy, r, iris_bgr = self._iris[side]
            shift = self._eye_shift[side]
            eyelids.paint_sclera(img, lid_now, lid_rest, None, (cx + shift[0], cy + shift[1], r, iris_bgr),
                                 self.render_cfg["eyelids"])
            eyelids.paint_lid(img, lid_now, lid_rest, self._lid_skin[side], self.render_cfg["eyelids"])
            amount = eyelids.closure(self._src_lid_gap[sl], dst_gap[sl])
            if amount > 0.2:
                eyelids.draw_lash_line(img, lid_now, (amount - 0.2) / 0.8, self.render_cfg["eyelids"])

    def _camera(self, img, light, noise_draws):
        """Lighting jitter (a smooth gain field, white balance, offset) and
        sensor noise, in one float pass."""
        rc = self.render_cfg
        j = self.lighting_jitter
        out = None
        if j > 0:
            gain = 1.0 + rc["lighting_gain"] * j * light[0]
            gx, gy = rc["lighting_gradient"] * j * light[2], rc["lighting_gradient"] * j * light[3]
            colour = 1.0 + rc["lighting_colour"] * j * light[4:7]
            field = gain * (1.0 + gx * np.linspace(-1, 1, 8)[None, :] + gy * np.linspace(-1, 1, 6)[:, None])
            field3 = (field[..., None] * colour).astype(np.float32)
            field3 = cv2.resize(field3, (self.width, self.height), interpolation=cv2.INTER_LINEAR)
            out = cv2.multiply(img, field3, dtype=cv2.CV_32F)
            bias = float(rc["lighting_bias"] * j * light[1])
        else:
            out = img.astype(np.float32)
            bias = 0.0
        if self.noise > 0:
            if self._noise_bank is None:
                self._noise_bank = np.random.default_rng(12345).standard_normal(
                    (self.height + _NOISE_PAD, self.width + _NOISE_PAD, 3)).astype(np.float32)
            dx = int(noise_draws[0] * _NOISE_PAD) % _NOISE_PAD
            dy = int(noise_draws[1] * _NOISE_PAD) % _NOISE_PAD
            sigma = self.noise if noise_draws[2] < 0.5 else -self.noise
            out = cv2.scaleAdd(self._noise_bank[dy:dy + self.height, dx:dx + self.width], sigma, out)
        bias += 0.5   # round to nearest
        out = cv2.max(cv2.add(out, (bias, bias, bias, 0)), 0.0)
        return cv2.convertScaleAbs(out)

    def render(self, values, seed=None):
        """HxWx3 uint8 BGR image of the face for an actuator vector."""
        v = check_values(self.robot, values)
        rng = np.random.default_rng(seed) if seed is not None else self._rng
        motion = rng.standard_normal(4)
        light = rng.standard_normal(7)
        noise_draws = rng.random(3)
        face_pts, _ = self._displaced(v)
        dst = self._all_points(face_pts, motion if self.head_motion > 0 else None)
        src_tri, dst_gap = self._opening_sources(dst)
        img = self.warper.warp(self.face.image, dst, src_tri)
        self._shade(img)
        self._mouth(img, dst)
        self._lids(img, dst, dst_gap)
        if self.lighting_jitter > 0 or self.noise > 0:
            img = self._camera(img, light, noise_draws)
        return img
