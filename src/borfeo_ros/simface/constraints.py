"""Keep the eye and mouth openings physical: lids and lips do not cross.

A displacement may push an upper lid below its lower lid, or (from a photo
whose lips are already closed) press the lips past each other. The fix at
the opening's rim alone would squash the skin next to it, so a correction
at the rim is spread smoothly over the surrounding skin: a harmonic
interpolation on the mesh graph (skin edges only) from the rim (the
correction) to a few rings of vertices away (zero), precomputed once as a
linear operator.
"""

import numpy as np

from . import topology


def _adjacency(triangles, n):
    tri = np.asarray(triangles)
    edges = np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]])
    edges = np.unique(np.sort(edges, axis=1), axis=0)
    adj = np.zeros((n, n), dtype=bool)
    adj[edges[:, 0], edges[:, 1]] = True
    adj[edges[:, 1], edges[:, 0]] = True
    return adj


def harmonic_operator(triangles, n, rim, hops=4):
    """(n, len(rim)) matrix: rim values -> smooth values on every vertex."""
    adj = _adjacency(triangles, n)
    rim = list(rim)
    dist = np.full(n, np.inf)
    dist[rim] = 0
    frontier = np.zeros(n, dtype=bool)
    frontier[rim] = True
    for d in range(1, hops + 1):
        frontier = adj[frontier].any(axis=0) & ~np.isfinite(dist)
        dist[frontier] = d
    free = np.flatnonzero(np.isfinite(dist) & (dist > 0))
    op = np.zeros((n, len(rim)))
    op[rim, np.arange(len(rim))] = 1.0
    if len(free) == 0:
        return op
    deg = adj.sum(axis=1).astype(np.float64)
    lap = np.diag(deg) - adj.astype(np.float64)
    l_ff = lap[np.ix_(free, free)]
    l_fr = lap[np.ix_(free, rim)]
    op[free] = np.linalg.solve(l_ff, -l_fr)
    return op


class OpeningConstraints:
    """Corrects lid and lip crossings in a face frame, spread over the skin."""

    def __init__(self, skin_triangles, src_face_frame, hops=4):
        self.upper_lid = np.array([u for u, _ in topology.lid_pairs()])
        self.lower_lid = np.array([l for _, l in topology.lid_pairs()])
        self.upper_lip = np.array([u for u, _ in topology.lip_pairs()])
        self.lower_lip = np.array([l for _, l in topology.lip_pairs()])
        rim = np.concatenate([self.upper_lid, self.lower_lid, self.upper_lip, self.lower_lip])
        self.rim = rim
        self.op = harmonic_operator(skin_triangles, topology.N_VERTICES, rim, hops)
        fr = np.asarray(src_face_frame)
        # Lips of the photo may overlap a little at rest: that is their floor.
        self.lip_floor = np.minimum(fr[self.lower_lip, 1] - fr[self.upper_lip, 1], 0.0)

    def correction(self, face_frame):
        """(478, 2) correction (in the face frame) for displaced points."""
        fr = face_frame
        n_lid, n_lip = len(self.upper_lid), len(self.upper_lip)
        rim_dy = np.zeros(len(self.rim))
        lid_gap = fr[self.lower_lid, 1] - fr[self.upper_lid, 1]
        rim_dy[:n_lid] = np.minimum(lid_gap, 0.0)           # the upper lid stops on the lower one
        lip_gap = fr[self.lower_lip, 1] - fr[self.upper_lip, 1]
        over = np.minimum(lip_gap - self.lip_floor, 0.0)    # pressed lips meet in the middle
        rim_dy[2 * n_lid:2 * n_lid + n_lip] = over / 2.0
        rim_dy[2 * n_lid + n_lip:] = -over / 2.0
        out = np.zeros((topology.N_VERTICES, 2))
        if rim_dy.any():
            out[:, 1] = self.op @ rim_dy
        return out
