"""Index sets of the MediaPipe 478-point face mesh (the mesh, not any robot).

Indices follow MediaPipe's face_mesh / FaceLandmarker numbering (468 surface
vertices + 10 iris points when refined). "Left" and "right" are the face's
own sides: the face's left eye (263, 362) appears on the image's right in an
unmirrored photo.
"""

N_VERTICES = 478
N_SURFACE = 468

# Eyelid margins, corner to corner, each upper vertex paired with the lower
# vertex below it (same order).
RIGHT_EYE_OUTER, RIGHT_EYE_INNER = 33, 133
RIGHT_UPPER_LID = (246, 161, 160, 159, 158, 157, 173)
RIGHT_LOWER_LID = (7, 163, 144, 145, 153, 154, 155)
LEFT_EYE_OUTER, LEFT_EYE_INNER = 263, 362
LEFT_UPPER_LID = (466, 388, 387, 386, 385, 384, 398)
LEFT_LOWER_LID = (249, 390, 373, 374, 380, 381, 382)

RIGHT_IRIS = (468, 469, 470, 471, 472)
LEFT_IRIS = (473, 474, 475, 476, 477)

# Inner lip contour (the mouth opening), corner to corner, upper and lower
# paired the same way; and the outer lip contour.
MOUTH_CORNER_RIGHT, MOUTH_CORNER_LEFT = 78, 308
UPPER_INNER_LIP = (191, 80, 81, 82, 13, 312, 311, 310, 415)
LOWER_INNER_LIP = (95, 88, 178, 87, 14, 317, 402, 318, 324)
OUTER_LIP_CORNER_RIGHT, OUTER_LIP_CORNER_LEFT = 61, 291
UPPER_OUTER_LIP = (185, 40, 39, 37, 0, 267, 269, 270, 409)
LOWER_OUTER_LIP = (146, 91, 181, 84, 17, 314, 405, 321, 375)

# The silhouette ring, clockwise from the forehead top.
FACE_OVAL = (10, 338, 297, 332, 284, 251, 389, 356, 454, 323, 361, 288, 397, 365, 379,
             378, 400, 377, 152, 148, 176, 149, 150, 136, 172, 58, 132, 93, 234, 127,
             162, 21, 54, 103, 67, 109)

# Points that facial action barely moves (nose ridge, eye corners, the
# contour at ear level, the forehead top): used to fit rigid motion away.
STABLE = (168, 6, 197, 195, 5, 4, 133, 362, 33, 263, 234, 454, 127, 356, 10, 151)

BROW_RIGHT = (70, 63, 105, 66, 107)
BROW_LEFT = (300, 293, 334, 296, 336)


def eye_ring(side):
    """Corner, upper lid, corner, lower lid reversed: the eye opening polygon."""
    if side == "R":
        return (RIGHT_EYE_OUTER,) + RIGHT_UPPER_LID + (RIGHT_EYE_INNER,) + RIGHT_LOWER_LID[::-1]
    return (LEFT_EYE_OUTER,) + LEFT_UPPER_LID + (LEFT_EYE_INNER,) + LEFT_LOWER_LID[::-1]


def inner_mouth_ring():
    """The mouth opening polygon: right corner, upper lip, left corner, lower lip back."""
    return (MOUTH_CORNER_RIGHT,) + UPPER_INNER_LIP + (MOUTH_CORNER_LEFT,) + LOWER_INNER_LIP[::-1]


def lid_pairs():
    """(upper, lower) vertex pairs of both eyes."""
    return list(zip(RIGHT_UPPER_LID, RIGHT_LOWER_LID)) + list(zip(LEFT_UPPER_LID, LEFT_LOWER_LID))


def lip_pairs():
    """(upper, lower) inner-lip vertex pairs."""
    return list(zip(UPPER_INNER_LIP, LOWER_INNER_LIP))


def opening_triangles(triangles):
    """(is_eye, is_mouth) masks: triangles spanning an eye or the mouth opening."""
    import numpy as np
    eye_sets = [set(eye_ring("R")), set(eye_ring("L"))]
    mouth_set = set(inner_mouth_ring())
    is_eye = np.array([any(set(t) <= s for s in eye_sets) for t in triangles])
    is_mouth = np.array([set(t) <= mouth_set for t in triangles])
    return is_eye, is_mouth


def skin_triangles(triangles):
    """Mask of the triangles that are skin (not an eye or mouth opening)."""
    is_eye, is_mouth = opening_triangles(triangles)
    return ~(is_eye | is_mouth)


NAMED_SETS = {
    "upper_lip": UPPER_OUTER_LIP + UPPER_INNER_LIP,
    "lower_lip": LOWER_OUTER_LIP + LOWER_INNER_LIP,
    "mouth_corners": (MOUTH_CORNER_RIGHT, MOUTH_CORNER_LEFT, OUTER_LIP_CORNER_RIGHT, OUTER_LIP_CORNER_LEFT),
    "upper_lids": RIGHT_UPPER_LID + LEFT_UPPER_LID,
    "lower_lids": RIGHT_LOWER_LID + LEFT_LOWER_LID,
    "brows": BROW_RIGHT + BROW_LEFT,
}


def vertex_set(spec):
    """A named set (NAMED_SETS), or a list of names and vertex ids."""
    if isinstance(spec, str):
        if spec not in NAMED_SETS:
            raise ValueError("unknown vertex set %r (known: %s)" % (spec, ", ".join(sorted(NAMED_SETS))))
        return list(NAMED_SETS[spec])
    out = []
    for item in spec:
        out.extend(vertex_set(item) if isinstance(item, str) else [int(item)])
    return out
