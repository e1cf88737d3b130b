"""Similarity fit between the model's mesh and a photo's landmarks.

The AU-to-mesh model lives in its own frame and units; a photo's landmarks
are pixels (x, y) plus MediaPipe's relative depth z. A 3D similarity
(Umeyama: scale, rotation, translation) fitted on stable points carries the
model's displacements into the photo: image displacement = scale * R @ d,
keeping x and y. Fitting in 3D handles a photo whose head is slightly
turned: the depth part of a displacement then shows up in the image.
"""

import numpy as np


def umeyama(src, dst, allow_reflection=False):
    """scale, R (3x3), t with dst ~= scale * R @ src + t (least squares)."""
    src = np.asarray(src, dtype=np.float64)
    dst = np.asarray(dst, dtype=np.float64)
    mu_s, mu_d = src.mean(axis=0), dst.mean(axis=0)
    a, b = src - mu_s, dst - mu_d
    cov = b.T @ a / len(src)
    u, s, vt = np.linalg.svd(cov)
    d = np.ones(len(s))
    if not allow_reflection and np.linalg.det(u) * np.linalg.det(vt) < 0:
        d[-1] = -1.0
    rot = u @ np.diag(d) @ vt
    var = (a ** 2).sum() / len(src)
    scale = float((s * d).sum() / var)
    t = mu_d - scale * rot @ mu_s
    return scale, rot, t


class ModelToImage:
    """Carries model-frame displacements (n, 3) into image pixels (n, 2)."""

    def __init__(self, model_rest, image_landmarks, points):
        points = list(points)
        self.scale, self.rot, self.t = umeyama(model_rest[points], image_landmarks[points])
        fitted = self.scale * model_rest[points] @ self.rot.T + self.t
        self.rms_px = float(np.sqrt(((fitted[:, :2] - image_landmarks[points, :2]) ** 2).sum(axis=1).mean()))
        self.linear = (self.scale * self.rot)[:2]          # (2, 3)

    def displacement(self, d3):
        """Model-frame displacements (n, 3) in image pixels (n, 2)."""
        return d3 @ self.linear.T

    @property
    def roll(self):
        """In-plane rotation of the face in the photo (radians)."""
        return float(np.arctan2(self.rot[1, 0], self.rot[0, 0]))
