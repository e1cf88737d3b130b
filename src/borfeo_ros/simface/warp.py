"""Piecewise-affine image warp over a triangle mesh.

Each frame, the destination triangles are rasterised into a triangle-index
map (one `cv2.fillConvexPoly` per triangle, sub-pixel), each pixel gets its
triangle's affine map back into the source photo, and `cv2.remap` samples
the photo. Only the bounding box of triangles that moved is rebuilt; the
rest of the frame is the photo itself, so a neutral face is the photo.

A triangle may use its own source vertices (`src_tri`): that is how eyelids
slide over the eye and how the inside of the mouth is handled, without
stretching what lies under them.
"""

import cv2
import numpy as np
from scipy.spatial import Delaunay

SUBPIXEL_BITS = 4
_SHIFT = float(1 << SUBPIXEL_BITS)


def outer_triangles(oval_points, width, height, ring_scale=1.35, n_border=6):
    """Points and triangles filling the frame outside a face outline.

    Returns (ring_points, border_points, triangles) where triangles index the
    concatenation [oval_points, ring_points, border_points] and lie outside
    the oval. The ring (the oval scaled about its centre) lets deformation
    fade out around the face; the border points keep the frame edge fixed.
    """
    oval = np.asarray(oval_points, dtype=np.float64)
    c = oval.mean(axis=0)
    ring = c + (oval - c) * ring_scale
    ring[:, 0] = np.clip(ring[:, 0], 1.0, width - 2.0)
    ring[:, 1] = np.clip(ring[:, 1], 1.0, height - 2.0)
    xs = np.linspace(-1.0, width, n_border + 1)
    ys = np.linspace(-1.0, height, n_border + 1)
    border = np.array([(x, ys[0]) for x in xs] + [(x, ys[-1]) for x in xs]
                      + [(xs[0], y) for y in ys[1:-1]] + [(xs[-1], y) for y in ys[1:-1]])
    pts = np.concatenate([oval, ring, border])
    tri = Delaunay(pts).simplices
    centroids = pts[tri].mean(axis=1)
    contour = oval.astype(np.float32).reshape(-1, 1, 2)
    outside = np.array([cv2.pointPolygonTest(contour, (float(x), float(y)), False) < 0
                        for x, y in centroids])
    return ring, border, tri[outside]


def affine_dst_to_src(dst_tri, src_tri, min_area=0.5):
    """(T, 6) coefficients (a, b, c, d, e, f): src = (a x + b y + c, d x + e y + f).

    A triangle squashed below `min_area` square pixels, or folded over (its
    orientation flipped), gets a plain translation (centroid to centroid):
    its affine would be near-singular or mirror the texture.
    """
    d = np.asarray(dst_tri, dtype=np.float64)
    s = np.asarray(src_tri, dtype=np.float64)
    x0, y0 = d[:, 0, 0], d[:, 0, 1]
    e1 = d[:, 1] - d[:, 0]
    e2 = d[:, 2] - d[:, 0]
    det = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
    g1 = s[:, 1] - s[:, 0]
    g2 = s[:, 2] - s[:, 0]
    src_det = g1[:, 0] * g2[:, 1] - g1[:, 1] * g2[:, 0]
    # Squashed or folded over (orientation flipped): translate instead.
    bad = (np.abs(det) < 2.0 * min_area) | (det * src_det < 0)
    det = np.where(bad, 1.0, det)
    # inverse of [e1 e2] (columns)
    i00, i01 = e2[:, 1] / det, -e2[:, 0] / det
    i10, i11 = -e1[:, 1] / det, e1[:, 0] / det
    f1 = s[:, 1] - s[:, 0]
    f2 = s[:, 2] - s[:, 0]
    # J = [f1 f2] @ inv([e1 e2])
    a = f1[:, 0] * i00 + f2[:, 0] * i10
    b = f1[:, 0] * i01 + f2[:, 0] * i11
    dd = f1[:, 1] * i00 + f2[:, 1] * i10
    e = f1[:, 1] * i01 + f2[:, 1] * i11
    c = s[:, 0, 0] - a * x0 - b * y0
    f = s[:, 0, 1] - dd * x0 - e * y0
    out = np.stack([a, b, c, dd, e, f], axis=1)
    if bad.any():   # collapsed triangle: translate
        shift = s[bad].mean(axis=1) - d[bad].mean(axis=1)
        nb = int(bad.sum())
        out[bad] = np.column_stack([np.ones(nb), np.zeros(nb), shift[:, 0],
                                    np.zeros(nb), np.ones(nb), shift[:, 1]])
    return out, np.abs(det) / 2.0


class PiecewiseAffineWarp:
    """Warp an image whose mesh vertices `src_points` move to new positions."""

    def __init__(self, src_points, triangles, width, height, moved_tol=0.02, map_step=2):
        self.src = np.asarray(src_points, dtype=np.float64)
        self.tri = np.asarray(triangles, dtype=np.int32)
        self.width, self.height = int(width), int(height)
        self.moved_tol = float(moved_tol)
        self.map_step = max(1, int(map_step))
        gx, gy = np.meshgrid(np.arange(self.width, dtype=np.float32),
                             np.arange(self.height, dtype=np.float32))
        self.grid_x, self.grid_y = gx, gy
        s = self.src[self.tri]
        self.src_area = np.abs(np.cross(s[:, 1] - s[:, 0], s[:, 2] - s[:, 0])) / 2.0
        self.last_idx = None      # (roi, idx at 1/map_step resolution) of the last warp
        self.last_area_ratio = None

    def warp(self, image, dst_points, src_tri=None, out=None):
        """The warped image (a new array unless `out`); the photo where nothing moved."""
        dst_points = np.asarray(dst_points, dtype=np.float64)
        dst = dst_points[self.tri]
        src = self.src[self.tri] if src_tri is None else src_tri
        moved = (np.abs(dst - src).max(axis=(1, 2)) > self.moved_tol)
        result = image.copy() if out is None else out
        self.last_idx = None
        if not moved.any():
            self.last_area_ratio = np.ones(len(self.tri))
            return result
        coeffs, dst_area = affine_dst_to_src(dst, src)
        self.last_area_ratio = dst_area / np.maximum(self.src_area, 1e-6)
        boxes = np.concatenate([dst[moved].reshape(-1, 2), src[moved].reshape(-1, 2)])
        x0 = int(max(0, np.floor(boxes[:, 0].min()) - 1))
        y0 = int(max(0, np.floor(boxes[:, 1].min()) - 1))
        x1 = int(min(self.width, np.ceil(boxes[:, 0].max()) + 2))
        y1 = int(min(self.height, np.ceil(boxes[:, 1].max()) + 2))
        if x1 <= x0 or y1 <= y0:
            return result
        # Maps are affine inside each triangle: build them at 1/step resolution
        # (sample points at the centres of step x step blocks) and resize.
        st = self.map_step
        hw, hh = -(-(x1 - x0) // st), -(-(y1 - y0) // st)
        idx = np.zeros((hh, hw), dtype=np.int32)
        off = np.array([x0 + (st - 1) / 2.0, y0 + (st - 1) / 2.0])
        pts = np.round((dst - off) / st * _SHIFT).astype(np.int32)
        lo, hi = dst.min(axis=1), dst.max(axis=1)
        inside = (hi[:, 0] >= x0) & (lo[:, 0] <= x1) & (hi[:, 1] >= y0) & (lo[:, 1] <= y1)
        for i in np.flatnonzero(inside):   # triangle order = drawing order: later ones win
            cv2.fillConvexPoly(idx, pts[i], int(i) + 1, cv2.LINE_8, SUBPIXEL_BITS)
        gx = self.grid_x[:hh, :hw] * st + np.float32(off[0])
        gy = self.grid_y[:hh, :hw] * st + np.float32(off[1])
        ax, bx, cx, ay, by, cy = (np.take(np.ascontiguousarray(
            np.concatenate([[ident], coeffs[:, k]]).astype(np.float32)), idx)
            for k, ident in enumerate((1.0, 0.0, 0.0, 0.0, 1.0, 0.0)))
        map_x = ax * gx + bx * gy + cx
        map_y = ay * gx + by * gy + cy
        if st > 1:
            size = (hw * st, hh * st)
            map_x = cv2.resize(map_x, size, interpolation=cv2.INTER_LINEAR)[:y1 - y0, :x1 - x0]
            map_y = cv2.resize(map_y, size, interpolation=cv2.INTER_LINEAR)[:y1 - y0, :x1 - x0]
        result[y0:y1, x0:x1] = cv2.remap(image, map_x, map_y, cv2.INTER_LINEAR,
                                         borderMode=cv2.BORDER_REPLICATE)
        self.last_idx = ((x0, y0, x1, y1), idx)
        return result
