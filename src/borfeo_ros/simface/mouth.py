"""The inside of the mouth, painted where the lips part.

The base photo has closed (or nearly closed) lips, so there is nothing to
warp into the opening. Inside the displaced inner-lip contour we paint a
cavity: dark red-brown, darkest at the back and in the corners, upper teeth
as a light band under the upper lip (shaded towards the corners, faint gaps
between teeth), lower teeth and a tongue hint when the mouth opens wide.
The paint fades in over the first pixels of local opening (and is absent
where the lips touch or press past each other), so a neutral face is left
untouched. Geometry is computed along the corner-to-corner axis, so a
tilted face works too.
"""

import cv2
import numpy as np

DEFAULTS = {
    "cavity": [52, 58, 116],        # BGR, dark red-brown near the lips
    "cavity_dark": [24, 24, 54],    # BGR, the back of the mouth
    "teeth": [162, 202, 230],       # BGR, warm ivory
    "tongue": [78, 86, 150],        # BGR
    "teeth_height": 0.09,           # upper teeth band, fraction of mouth width
    "tooth_width": 0.085,           # fraction of mouth width
    "tooth_gaps": 0.12,             # darkening between teeth
    "fade_px": 2.5,                 # local opening (px) over which the paint fades in
    "lower_teeth_from": 0.28,       # opening / mouth width where lower teeth show
    "blur": 1.0,                    # softening of the painted interior (px)
}


def _smooth(t):
    t = np.clip(t, 0.0, 1.0)
    return t * t * (3.0 - 2.0 * t)


def paint_mouth(image, ring, neutral_gap=None, cfg=None):
    """Paint the mouth interior into `image` (in place); returns (roi, alpha) or None.

    ring: (2n+2, 2) inner-lip polygon: right corner, n upper points (right to
    left), left corner, n lower points (left to right).
    neutral_gap: (n,) lip gaps of the base photo (pixels; <= 0 for closed
    lips): only growth beyond them opens the mouth.
    """
    cfg = dict(DEFAULTS, **(cfg or {}))
    ring = np.asarray(ring, dtype=np.float64)
    n = (len(ring) - 2) // 2
    c_r, c_l = ring[0], ring[n + 1]
    upper = ring[1:n + 1]
    lower = ring[n + 2:][::-1]            # right to left, like upper
    h, w = image.shape[:2]
    x0 = int(max(0, np.floor(ring[:, 0].min()) - 2))
    y0 = int(max(0, np.floor(ring[:, 1].min()) - 2))
    x1 = int(min(w, np.ceil(ring[:, 0].max()) + 3))
    y1 = int(min(h, np.ceil(ring[:, 1].max()) + 3))
    if x1 - x0 < 2 or y1 - y0 < 2:
        return None

    # Mouth frame: u along right corner -> left corner, v perpendicular (down).
    axis = c_l - c_r
    width = float(np.hypot(*axis))
    if width < 2.0:
        return None
    ex = axis / width
    ey = np.array([-ex[1], ex[0]])
    if ey[1] < 0:
        ey = -ey

    def to_uv(p):
        d = p - c_r
        return d @ ex, d @ ey

    uu, uv = to_uv(np.vstack([c_r, upper, c_l]))
    lu, lv = to_uv(np.vstack([c_r, lower, c_l]))
    n0 = np.zeros(n) if neutral_gap is None else np.maximum(np.asarray(neutral_gap, dtype=np.float64), 0.0)
    pair_open = (lv[1:-1] - uv[1:-1]) - n0
    fade = max(cfg["fade_px"], 1e-6)
    if pair_open.max() <= 0.0:
        return None
    order_u, order_l = np.argsort(uu), np.argsort(lu)

    gx, gy = np.meshgrid(np.arange(x0, x1, dtype=np.float64), np.arange(y0, y1, dtype=np.float64))
    pu = (gx - c_r[0]) * ex[0] + (gy - c_r[1]) * ex[1]
    pv = (gx - c_r[0]) * ey[0] + (gy - c_r[1]) * ey[1]
    top = np.interp(pu, uu[order_u], uv[order_u])
    bottom = np.interp(pu, lu[order_l], lv[order_l])
    raw_gap = bottom - top
    open_u = np.interp(pu, np.concatenate([[uu[0]], (uu[1:-1] + lu[1:-1]) / 2.0, [uu[-1]]]),
                       np.concatenate([[0.0], n0, [0.0]]))
    local = _smooth((raw_gap - open_u - 0.8) / fade)    # 0 where the lips touch or cross
    gap = np.maximum(raw_gap, 1e-3)
    t = np.clip((pv - top) / gap, 0.0, 1.0)             # 0 at the upper lip, 1 at the lower
    un = np.clip(pu / width, 0.0, 1.0)
    centre = 1.0 - (2.0 * un - 1.0) ** 2                 # 1 mid-mouth, 0 at the corners

    cavity = np.array(cfg["cavity"], dtype=np.float64)
    dark = np.array(cfg["cavity_dark"], dtype=np.float64)
    depth = (0.45 + 0.55 * np.sin(np.pi * t)) * (0.55 + 0.45 * centre)
    depth = np.clip(depth + 0.35 * (1.0 - centre), 0.0, 1.0)
    colour = cavity + (dark - cavity) * depth[..., None]

    max_gap = float(gap.max())
    # Upper teeth: a band just under the upper lip.
    band = min(cfg["teeth_height"] * width, 0.5 * max_gap)
    below_lip = pv - top
    teeth_a = _smooth((below_lip + 0.6) / 1.2) * _smooth((band - below_lip) / 1.5) * _smooth((centre - 0.3) / 0.35)
    tw = max(cfg["tooth_width"] * width, 2.0)
    phase = np.abs(((pu - width / 2.0) / tw + 0.5) % 1.0 - 0.5)     # 0 mid-tooth, 0.5 at a gap
    gaps = 1.0 - cfg["tooth_gaps"] * _smooth((phase - 0.36) / 0.14)
    teeth = np.array(cfg["teeth"], dtype=np.float64)
    tshade = (0.7 + 0.3 * centre) * gaps * (1.0 - 0.12 * np.clip(below_lip / max(band, 1.0), 0, 1))
    colour = colour + (teeth * tshade[..., None] - colour) * teeth_a[..., None]

    # Lower teeth and tongue, for a wide opening.
    wide = _smooth((max_gap / width - cfg["lower_teeth_from"]) / 0.15)
    if wide > 0:
        above_lip = bottom - pv
        lband = min(0.06 * width, 0.25 * max_gap)
        lt_a = wide * 0.7 * _smooth(above_lip / 1.2) * _smooth((lband - above_lip) / 1.5) \
            * _smooth((centre - 0.35) / 0.35)
        tongue = np.array(cfg["tongue"], dtype=np.float64) * (0.6 + 0.4 * centre[..., None])
        tongue_a = wide * 0.8 * _smooth((t - 0.55) / 0.3) * (1.0 - lt_a)
        colour = colour + (tongue - colour) * tongue_a[..., None]
        colour = colour + (teeth * 0.85 * gaps[..., None] - colour) * lt_a[..., None]

    # Upper lip's shadow on what lies under it.
    colour *= (0.85 + 0.15 * _smooth(below_lip / max(0.04 * width, 1.0)))[..., None]
    colour = colour.astype(np.float32)
    if cfg["blur"] > 0:
        colour = cv2.GaussianBlur(colour, (0, 0), cfg["blur"])

    # Feathered polygon mask, limited to where the lips actually part.
    mask = np.zeros((y1 - y0, x1 - x0), dtype=np.uint8)
    pts = np.round((ring - (x0, y0)) * 16).astype(np.int32)
    cv2.fillPoly(mask, [pts], 255, cv2.LINE_AA, 4)
    alpha = cv2.GaussianBlur(mask, (3, 3), 0).astype(np.float32) / 255.0 * local.astype(np.float32)
    if alpha.max() <= 0.0:
        return None
    roi = image[y0:y1, x0:x1].astype(np.float32)
    a = alpha[..., None]
    image[y0:y1, x0:x1] = np.clip(roi * (1.0 - a) + colour * a, 0, 255).astype(np.uint8)
    return (x0, y0, x1, y1), alpha
