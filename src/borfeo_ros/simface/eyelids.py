"""Eyelids: closure, the lash line of a closing lid, the sclera of a wide eye.

The warp keeps the eyeball still (the eye opening's triangles translate with
the eye corners, they are never squashed or stretched): a closing lid's skin
slides over it. What that leaves to paint: the dark line of the lashes where
the lids meet (fading in with closure), and, when the upper lid retracts
(AU5), the white of the eye it uncovers above the iris -- the photo has no
pixels for it.
"""

import cv2
import numpy as np

DEFAULTS = {
    "lash_colour": [40, 44, 62],   # BGR, dark brown
    "lash_width": 0.035,           # fraction of the eye's width
    "lash_strength": 0.55,
    "sclera": [170, 184, 204],     # BGR, in the shade of the lid
    "sclera_fade_px": 1.5,
    "lid_shadow": 0.4,             # darkening of the sclera just under the lid
    "lid_cover": 0.8,              # opacity of the skin laid over a closing lid
    "lid_margin_shade": 0.25,      # the lid darkens towards its margin
}


def closure(src_gap, dst_gap):
    """0 (as open as the photo, or wider) .. 1 (closed), from lid-pair gaps."""
    src = float(np.mean(src_gap))
    if src <= 1e-6:
        return 0.0
    return float(np.clip(1.0 - np.mean(np.maximum(dst_gap, 0.0)) / src, 0.0, 1.0))


def draw_lash_line(image, lid_points, amount, cfg=None):
    """Darken along the upper lid margin (corner, upper lid..., corner), in place."""
    cfg = dict(DEFAULTS, **(cfg or {}))
    a = float(amount) * cfg["lash_strength"]
    if a <= 0.01:
        return
    pts = np.asarray(lid_points, dtype=np.float64)
    eye_w = float(np.hypot(*(pts[-1] - pts[0])))
    thick = max(1, int(round(cfg["lash_width"] * eye_w * (0.5 + 0.5 * amount))))
    h, w = image.shape[:2]
    x0 = int(max(0, pts[:, 0].min() - thick - 2))
    y0 = int(max(0, pts[:, 1].min() - thick - 2))
    x1 = int(min(w, pts[:, 0].max() + thick + 3))
    y1 = int(min(h, pts[:, 1].max() + thick + 3))
    if x1 <= x0 or y1 <= y0:
        return
    mask = np.zeros((y1 - y0, x1 - x0), dtype=np.uint8)
    p = np.round((pts - (x0, y0)) * 16).astype(np.int32).reshape(-1, 1, 2)
    cv2.polylines(mask, [p], False, 255, thick, cv2.LINE_AA, 4)
    alpha = (cv2.GaussianBlur(mask, (5, 5), 0).astype(np.float32) / 255.0 * a)[..., None]
    roi = image[y0:y1, x0:x1].astype(np.float32)
    colour = np.array(cfg["lash_colour"], dtype=np.float32)
    image[y0:y1, x0:x1] = np.clip(roi * (1 - alpha) + colour * alpha, 0, 255).astype(np.uint8)


def _between(now, rest, x0, y0, x1, y1):
    """Pixel grid of a box with the two lid curves interpolated on it."""
    gx, gy = np.meshgrid(np.arange(x0, x1, dtype=np.float64), np.arange(y0, y1, dtype=np.float64))
    o_now, o_rest = np.argsort(now[:, 0]), np.argsort(rest[:, 0])
    y_now = np.interp(gx, now[o_now, 0], now[o_now, 1])
    y_rest = np.interp(gx, rest[o_rest, 0], rest[o_rest, 1])
    return gx, gy, y_now, y_rest


def _box(pts, shape, pad=2):
    h, w = shape[:2]
    x0 = int(max(0, np.floor(pts[:, 0].min()) - pad))
    y0 = int(max(0, np.floor(pts[:, 1].min()) - pad))
    x1 = int(min(w, np.ceil(pts[:, 0].max()) + pad + 1))
    y1 = int(min(h, np.ceil(pts[:, 1].max()) + pad + 1))
    return x0, y0, x1, y1


def _lid_grid(image, lid_now, lid_rest, lowered, least):
    """(now, box, grid) to paint between a lid's margin now and at rest: the margin now as an
    array, the box around both margins and `_between` over it; None when the lid moved by
    `least` px or less (down when `lowered`, else up) or the box is too small to paint."""
    now = np.asarray(lid_now, dtype=np.float64)
    rest = np.asarray(lid_rest, dtype=np.float64)
    moved = now[:, 1] - rest[:, 1] if lowered else rest[:, 1] - now[:, 1]
    if moved.max() <= least:
        return None
    box = _box(np.vstack([now, rest]), image.shape)
    x0, y0, x1, y1 = box
    if x1 - x0 < 2 or y1 - y0 < 2:
        return None
    return now, box, _between(now, rest, x0, y0, x1, y1)


def _blend(image, box, colour, alpha):
    x0, y0, x1, y1 = box
    a = cv2.GaussianBlur(alpha.astype(np.float32), (3, 3), 0)[..., None]
    roi = image[y0:y1, x0:x1].astype(np.float32)
    image[y0:y1, x0:x1] = np.clip(roi * (1 - a) + colour.astype(np.float32) * a, 0, 255).astype(np.uint8)


def _side_taper(gx, now, px=2.0):
    return np.clip((gx - now[:, 0].min()) / px, 0, 1) * np.clip((now[:, 0].max() - gx) / px, 0, 1)


def paint_lid(image, lid_now, lid_rest, skin, cfg=None):
    """Smooth lid skin where the upper lid came down over the eye, in place.

    The warp stretches the few pixels of lid skin the photo has; this lays
    the photo's own skin colour over the part of the eye the lid now covers
    (darker towards the margin), keeping some of the warped texture.
    """
    cfg = dict(DEFAULTS, **(cfg or {}))
    found = _lid_grid(image, lid_now, lid_rest, lowered=True, least=0.5)
    if found is None:
        return
    now, box, (gx, gy, y_now, y_rest) = found
    x0, y0, x1, y1 = box
    span = np.maximum(y_now - y_rest, 1e-3)
    depth = np.clip((gy - y_rest) / span, 0.0, 1.0)          # 0 at the old margin, 1 at the new
    fade = max(float(cfg["sclera_fade_px"]), 1e-3)
    inside = np.clip((gy - y_rest + 1.0) / fade, 0, 1) * np.clip((y_now - gy) / fade + 0.5, 0, 1)
    inside *= np.clip((y_now - y_rest) / (2.0 * fade), 0, 1) * _side_taper(gx, now)
    if inside.max() <= 0:
        return
    shade = 1.0 - float(cfg["lid_margin_shade"]) * depth ** 2
    # Half the photo's skin colour, half the local (blurred) warped colour:
    # smooth skin that still matches the light around the eye.
    local = cv2.GaussianBlur(image[y0:y1, x0:x1].astype(np.float32), (0, 0), 3.0)
    colour = (0.5 * np.asarray(skin, dtype=np.float64) + 0.5 * local) * shade[..., None]
    _blend(image, box, colour, inside * float(cfg["lid_cover"]))


def paint_sclera(image, lid_now, lid_rest, sclera=None, iris=None, cfg=None):
    """Paint the eye a raised upper lid uncovers (in place).

    lid_now, lid_rest: (n, 2) upper-lid margins corner to corner (the rest
    margin carried with the eye); iris: (cx, cy, radius, bgr) of the iris,
    whose top the lid hid; sclera: its colour (default from cfg).
    """
    cfg = dict(DEFAULTS, **(cfg or {}))
    found = _lid_grid(image, lid_now, lid_rest, lowered=False, least=0.3)
    if found is None:
        return
    now, box, (gx, gy, top, bottom) = found
    depth = np.clip((gy - top) / np.maximum(bottom - top, 1e-3), 0.0, 1.0)
    fade = max(float(cfg["sclera_fade_px"]), 1e-3)
    inside = np.clip((gy - top) / fade + 0.5, 0, 1) * np.clip((bottom + 1.0 - gy) / fade, 0, 1)
    inside *= np.clip((bottom - top) / fade, 0, 1) * _side_taper(gx, now)
    if inside.max() <= 0.0:
        return
    base = np.asarray(cfg["sclera"] if sclera is None else sclera, dtype=np.float64)
    colour = np.broadcast_to(base, gx.shape + (3,)).copy()
    if iris is not None:
        cx, cy, r, iris_bgr = iris
        d = np.hypot(gx - cx, gy - cy)
        in_iris = np.clip((r - d) / 1.2 + 0.5, 0, 1)[..., None]
        colour = colour * (1 - in_iris) + np.asarray(iris_bgr, dtype=np.float64) * in_iris
    shade = 1.0 - cfg["lid_shadow"] * (1.0 - depth) ** 2
    _blend(image, box, colour * shade[..., None], inside)
