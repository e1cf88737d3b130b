"""Make a face twin: a framed neutral photo plus its 478 face-mesh landmarks.

A twin folder is what the simulated face warps: `face.png` (the frame the
renderer starts from), `landmarks.npy` (478 x 3 float32: x, y in pixels of
face.png, z in the same pixel units, MediaPipe's relative depth), the same
numbers as `landmarks.csv`, and `face.yaml` (size, source, how it was made).

Only this module needs mediapipe (0.10.21, the last wheel that ships the
`solutions.face_mesh` models); the renderer reads the folder with numpy and
OpenCV alone. Use it on a lab's photo of its own robot at the neutral pose
to make the simulated face look like that robot.
"""

import argparse
import datetime
import os
import sys

import cv2
import numpy as np
import yaml

N_LANDMARKS = 478
IMAGE_FILE = "face.png"
LANDMARKS_FILE = "landmarks.npy"
LANDMARKS_CSV = "landmarks.csv"
META_FILE = "face.yaml"


class MediapipeMissing(RuntimeError):
    """mediapipe is not installed; the message says how to install it."""


def _face_mesh():
    try:
        import mediapipe as mp  # noqa: F401 (optional, only for making twins)
        from mediapipe.python.solutions import face_mesh
    except ImportError as e:
        raise MediapipeMissing(
            "making a face twin needs mediapipe (not needed to render): "
            "pip install --no-deps mediapipe==0.10.21 absl-py attrs flatbuffers "
            "'protobuf>=4.25.3,<5'  (import failed: %s)" % e) from None
    return mp, face_mesh


def detect_landmarks(bgr):
    """(478, 3) float64 landmarks of the largest face in a BGR image, pixels.

    Raises ValueError when no face is found.
    """
    mp, face_mesh = _face_mesh()
    h, w = bgr.shape[:2]
    with face_mesh.FaceMesh(static_image_mode=True, max_num_faces=1,
                            refine_landmarks=True, min_detection_confidence=0.5) as fm:
        result = fm.process(cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB))
    if not result.multi_face_landmarks:
        raise ValueError("mediapipe found no face in the photo")
    lm = result.multi_face_landmarks[0].landmark
    if len(lm) != N_LANDMARKS:
        raise ValueError("expected %d landmarks, got %d" % (N_LANDMARKS, len(lm)))
    return np.array([[p.x * w, p.y * h, p.z * w] for p in lm], dtype=np.float64)


def frame_face(bgr, landmarks, width=640, height=480, face_width=0.36, center_y=0.5):
    """Scale and shift the photo so the face is `face_width` of the frame wide,
    centred horizontally, its landmark centre at `center_y` of the height.

    Returns the framed image and the 2x3 affine used (photo -> frame).
    """
    xy = landmarks[:, :2]
    lo, hi = xy.min(axis=0), xy.max(axis=0)
    scale = face_width * width / float(hi[0] - lo[0])
    cx, cy = (lo + hi) / 2.0
    m = np.array([[scale, 0.0, width / 2.0 - scale * cx],
                  [0.0, scale, center_y * height - scale * cy]])
    interp = cv2.INTER_AREA if scale < 1 else cv2.INTER_CUBIC
    framed = cv2.warpAffine(bgr, m, (width, height), flags=interp, borderMode=cv2.BORDER_REPLICATE)
    return framed, m


def make_twin(photo, out_dir, width=640, height=480, face_width=0.36, center_y=0.5,
              source="", license_note=""):
    """Frame `photo` (a path or a BGR array), find its landmarks, write the folder.

    Returns the path of the folder's face.yaml.
    """
    if isinstance(photo, str):
        image = cv2.imread(photo, cv2.IMREAD_COLOR)
        if image is None:
            raise ValueError("cannot read image %s" % photo)
        source = source or os.path.abspath(photo)
    else:
        image = np.asarray(photo)
    first = detect_landmarks(image)
    framed, affine = frame_face(image, first, width, height, face_width, center_y)
    # Detect again on the framed image: the landmarks must match its pixels.
    landmarks = detect_landmarks(framed)

    os.makedirs(out_dir, exist_ok=True)
    cv2.imwrite(os.path.join(out_dir, IMAGE_FILE), framed)
    np.save(os.path.join(out_dir, LANDMARKS_FILE), landmarks.astype(np.float32))
    np.savetxt(os.path.join(out_dir, LANDMARKS_CSV), landmarks, delimiter=",", fmt="%.3f",
               header="x,y,z (pixels of %s; z: mediapipe relative depth in x units); row i = landmark i"
               % IMAGE_FILE, comments="")
    import mediapipe as mp
    meta = {
        "image": IMAGE_FILE,
        "landmarks": LANDMARKS_FILE,
        "width": int(width),
        "height": int(height),
        "n_landmarks": N_LANDMARKS,
        "landmark_model": "mediapipe %s solutions.face_mesh (refine_landmarks=True)" % mp.__version__,
        "source": source,
        "license": license_note,
        "framing": {"face_width": float(face_width), "center_y": float(center_y),
                    "affine_photo_to_frame": [[round(float(v), 6) for v in row] for row in affine]},
        "made": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "made_by": "scripts/make_face_twin (borfeo_ros.simface.twin)",
    }
    path = os.path.join(out_dir, META_FILE)
    with open(path, "w") as f:
        yaml.safe_dump(meta, f, sort_keys=False)
    return path


def main(argv=None):
    """`make_face_twin`: a twin folder from a neutral frontal photo."""
    parser = argparse.ArgumentParser(
        prog="make_face_twin",
        description="Make a simulated-face folder from a neutral frontal photo "
                    "(e.g. your robot at its neutral pose). Needs mediapipe.")
    parser.add_argument("photo", help="input photo (any format OpenCV reads)")
    parser.add_argument("out_dir", help="folder to write face.png, landmarks.npy/.csv, face.yaml")
    parser.add_argument("--width", type=int, default=640)
    parser.add_argument("--height", type=int, default=480)
    parser.add_argument("--face-width", type=float, default=0.36,
                        help="face width as a fraction of the frame width (default 0.36)")
    parser.add_argument("--center-y", type=float, default=0.5,
                        help="vertical position of the face centre, fraction of the height")
    parser.add_argument("--source", default="", help="where the photo comes from (recorded)")
    parser.add_argument("--license", default="", help="the photo's license (recorded)")
    args = parser.parse_args(argv)
    try:
        path = make_twin(args.photo, args.out_dir, args.width, args.height, args.face_width,
                         args.center_y, args.source, args.license)
    except MediapipeMissing as e:
        print("make_face_twin: %s" % e, file=sys.stderr)
        return 2
    except ValueError as e:
        print("make_face_twin: %s" % e, file=sys.stderr)
        return 1
    print("wrote %s" % os.path.dirname(path))
    print("point your face file's base_face at this folder to render it")
    return 0
