"""Py-Feat 2.1.5's ResMaskNet (the paper's scorer): RetinaFace-R34 + ResMaskNet.

py-feat downloads its weights from the Hugging Face hub on first use, into
its own ``feat/resources`` folder laid out as a huggingface_hub cache
(``models--py-feat--NAME/refs/main`` holding a commit id,
``models--py-feat--NAME/snapshots/<commit>/<file>``). An unreachable hub
makes huggingface_hub retry for minutes, so before anything heavy is
imported this backend

1. checks that every weight file it needs is in that cache (pure file-system
   look-ups, a few milliseconds) and raises ModelUnavailable naming the
   missing files and how to provide them;
2. checks that py-feat's dependencies (torchvision, xgboost,
   huggingface_hub, ...) are importable, without importing them, and raises
   MissingDependency naming the pip packages;
3. only then sets ``HF_HUB_OFFLINE=1`` (unless ``offline=False``), imports
   feat and builds ``feat.Detectorv1`` with everything but the face and
   emotion models switched off.

The package locations are found with importlib.util.find_spec: nothing from
feat is imported before the checks pass (feat's __init__ imports xgboost,
torchvision and huggingface_hub).
"""

import importlib.util
import logging
import os
import threading
import time
import warnings
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np

from borfeo_ros.scoring.backend_base import Backend, MissingDependency, ModelUnavailable
from borfeo_ros.scoring.result import EmotionResult, no_face_result

# (repo id, acceptable file names: the first is what py-feat asks for; any
# one of them is enough). RetinaFace is fetched with a fallback name.
REQUIRED_FILES: Tuple[Tuple[str, Tuple[str, ...]], ...] = (
    ("py-feat/retinaface_r34", ("model.safetensors", "retinaface_r34.safetensors")),
    ("py-feat/resmasknet", ("config.json",)),
    ("py-feat/resmasknet", ("ResMaskNet_Z_resmasking_dropout1_rot30.pth",)),
)

# (import name, pip distribution) that `from feat import Detectorv1` needs
# (measured on py-feat 2.1.5: the top-level modules in sys.modules after that
# import in a venv holding only what it needs, requirements-pyfeat.txt) and
# that this backend uses. tools/setup_pyfeat.sh installs all of them.
REQUIRED_MODULES: Tuple[Tuple[str, str], ...] = (
    ("torch", "torch (torch==2.14.1 with torchvision==0.29.1: tools/setup_pyfeat.sh)"),
    ("torchvision", "torchvision (built for the installed torch: tools/setup_pyfeat.sh)"),
    ("xgboost", "xgboost-cpu"),  # the `xgboost` module without the CUDA NCCL wheel
    ("huggingface_hub", "huggingface_hub"),
    ("safetensors", "safetensors"),
    ("skops", "skops"),
    ("timm", "timm"),
    ("torchcodec", "torchcodec"),
    ("tqdm", "tqdm"),
    ("skimage", "scikit-image"),
    ("plotly", "plotly"),
    ("pandas", "pandas"),
    ("PIL", "Pillow"),
    ("scipy", "scipy"),
    ("sklearn", "scikit-learn"),
    ("matplotlib", "matplotlib"),
    ("seaborn", "seaborn"),  # feat.plotting
    ("h5py", "h5py"),
    ("feat", "py-feat==2.1.5"),
)

_TRUE = ("1", "true", "yes", "on")

log = logging.getLogger(__name__)


def feat_package_dir() -> Optional[str]:
    """Where the feat package is installed (without importing it), or None."""
    try:
        spec = importlib.util.find_spec("feat")
    except (ImportError, ValueError):
        return None
    if spec is None or not spec.submodule_search_locations:
        return None
    return list(spec.submodule_search_locations)[0]


def default_cache_dir() -> Optional[str]:
    """py-feat's own weight cache: ``feat.utils.io.get_resource_path()`` = <feat>/resources."""
    d = feat_package_dir()
    return os.path.join(d, "resources") if d else None


def repo_folder(cache_dir: str, repo_id: str) -> str:
    """The folder a huggingface_hub cache keeps a repository in."""
    return os.path.join(cache_dir, "models--" + repo_id.replace("/", "--"))


def cached_file(cache_dir: str, repo_id: str, filename: str, revision: str = "main") -> Optional[str]:
    """Path of ``filename`` in a huggingface_hub cache, as try_to_load_from_cache resolves it, or None."""
    folder = repo_folder(cache_dir, repo_id)
    commit = revision
    ref = os.path.join(folder, "refs", revision)
    if os.path.isfile(ref):
        try:
            with open(ref, "r") as f:
                commit = f.read().strip()
        except OSError:
            return None
    elif not (len(revision) == 40 and all(c in "0123456789abcdef" for c in revision)):
        return None
    if not commit or "/" in commit or commit in (".", ".."):
        return None
    path = os.path.join(folder, "snapshots", commit, filename)
    return path if os.path.isfile(path) else None  # isfile follows symlinks: dangling = missing


def cache_commit(cache_dir: str, repo_id: str, revision: str = "main") -> Optional[str]:
    """The commit a huggingface_hub cache's ref `revision` names, or None."""
    ref = os.path.join(repo_folder(cache_dir, repo_id), "refs", revision)
    try:
        with open(ref) as f:
            return f.read().strip() or None
    except OSError:
        return None


def find_weights(cache_dir: str) -> Tuple[Dict[str, str], List[str]]:
    """(found "repo/file" -> path, missing "repo/file" descriptions)."""
    found, missing = {}, []
    for repo_id, names in REQUIRED_FILES:
        hit = None
        for name in names:
            hit = cached_file(cache_dir, repo_id, name)
            if hit:
                found["%s/%s" % (repo_id, name)] = hit
                break
        if not hit:
            missing.append("%s/%s" % (repo_id, " or ".join(names)))
    return found, missing


def missing_modules(modules: Sequence[Tuple[str, str]] = REQUIRED_MODULES) -> List[Tuple[str, str]]:
    """The (import name, pip name) pairs whose module cannot be found (nothing is imported)."""
    out = []
    for mod, pip_name in modules:
        try:
            spec = importlib.util.find_spec(mod)
        except (ImportError, ValueError):
            spec = None
        if spec is None:
            out.append((mod, pip_name))
    return out


def _offline_requested(option: Optional[bool]) -> bool:
    env = os.environ.get("HF_HUB_OFFLINE", "").strip().lower() in _TRUE
    if option is None:
        return True  # default: never download at run time
    return bool(option) or env


def _missing_weights_message(cache_dir, missing):
    lines = ["py-feat backend: model weights missing from py-feat's cache %s:" % cache_dir]
    lines += ["  - %s" % m for m in missing]
    lines += [
        "py-feat reads them as a huggingface_hub cache (models--py-feat--NAME/refs/main containing a commit id,",
        "models--py-feat--NAME/snapshots/<commit>/<file>). To provide them, on a machine with hub access run e.g.",
        "  huggingface-cli download py-feat/resmasknet config.json ResMaskNet_Z_resmasking_dropout1_rot30.pth "
        "--cache-dir %s" % cache_dir,
        "  huggingface-cli download py-feat/retinaface_r34 model.safetensors --cache-dir %s" % cache_dir,
        "and copy that folder here, or pass cache_dir=<a folder in that layout>. Downloads at run time are off "
        "(offline=True / HF_HUB_OFFLINE=1); the default backend 'minixception' needs no download.",
    ]
    return "\n".join(lines)


def check_available(cache_dir, offline, modules=REQUIRED_MODULES):
    """The weight files found (repo/file -> path), from the file system only; raises
    ModelUnavailable or MissingDependency saying what is missing and how to get it.
    Nothing heavy is imported: the backend's constructor and a launch's check both ask."""
    # 1. weights
    if cache_dir is None:
        missing = ["%s/%s" % (r, " or ".join(n)) for r, n in REQUIRED_FILES]
        if offline:
            raise ModelUnavailable(
                "py-feat backend: py-feat (feat) is not installed, so it has no weight cache; pass cache_dir=... "
                "and install py-feat==2.1.5. Needed files:\n" + "\n".join("  - " + m for m in missing),
                missing=missing)
        found = {}
    else:
        found, missing = find_weights(cache_dir)
        if missing and offline:
            raise ModelUnavailable(_missing_weights_message(cache_dir, missing), missing=missing)
    # 2. dependencies (find_spec only)
    absent = missing_modules(modules)
    if absent:
        raise MissingDependency(
            "py-feat backend: Python packages missing: %s (pip: %s).\nThey are an optional install in a "
            "separate venv: run tools/setup_pyfeat.sh and use .venv-pyfeat/bin/python (torchvision must be "
            "built for the installed torch; py-feat itself goes in with --no-deps). Or use the default "
            "backend 'minixception', which needs none of them."
            % (", ".join(m for m, _ in absent), " ".join(p.split(" ")[0] for _, p in absent)),
            missing=[m for m, _ in absent])
    return found


_build_lock = threading.Lock()


class PyFeatBackend(Backend):
    """RetinaFace + ResMaskNet through ``feat.Detectorv1``; largest face wins.

    Options: ``cache_dir`` (default: py-feat's own feat/resources),
    ``offline`` (default True: set HF_HUB_OFFLINE=1 before feat is imported
    and require every file to be cached; False lets py-feat download),
    ``device`` ("cpu"), ``face_detection_threshold`` (0.5),
    ``num_threads`` (torch.set_num_threads), ``face_box`` (fixed [x, y, w, h]:
    RetinaFace is skipped and that box is cropped as py-feat crops).
    ``load_seconds``: time to import feat and build the detector (logged).
    """

    name = "pyfeat"

    def __init__(self, cache_dir: Optional[str] = None, offline: Optional[bool] = None, device: str = "cpu",
                 face_detection_threshold: float = 0.5, num_threads: Optional[int] = None, face_box=None,
                 _required_modules: Sequence[Tuple[str, str]] = REQUIRED_MODULES):
        self.offline = _offline_requested(offline)
        self.cache_dir = cache_dir or default_cache_dir()
        self.face_detection_threshold = float(face_detection_threshold)
        self.face_box = None
        if face_box is not None:
            from borfeo_ros.scoring.face_detect import validate_box
            self.face_box = validate_box(face_box)

        self.weight_files = check_available(self.cache_dir, self.offline, _required_modules)

        # 3. build
        if self.offline:
            os.environ["HF_HUB_OFFLINE"] = "1"
        import torch

        if num_threads is not None:
            torch.set_num_threads(int(num_threads))
        self._torch = torch
        t0 = time.perf_counter()
        self.detector = self._build(device)
        self.load_seconds = time.perf_counter() - t0  # importing feat + building Detectorv1 (weights read)
        commits = [cache_commit(self.cache_dir, r) for r in ("py-feat/retinaface_r34", "py-feat/resmasknet")] \
            if self.cache_dir else [None, None]
        from importlib.metadata import version as dist_version
        self.version = "py-feat-%s/retinaface_r34@%s/resmasknet@%s" % (
            dist_version("py-feat"), (commits[0] or "?")[:12], (commits[1] or "?")[:12])
        log.info("py-feat backend: model loaded in %.2f s (%s, cache %s, device %s)",
                 self.load_seconds, self.version, self.cache_dir, device)

    def _build(self, device):
        with _build_lock:
            if self.offline:
                try:
                    import huggingface_hub.constants as hf_constants
                    hf_constants.HF_HUB_OFFLINE = True  # in case it was imported before the env var was set
                except Exception:  # pragma: no cover - depends on huggingface_hub version
                    pass
            import feat.detector as feat_detector
            import feat.utils.io as feat_io
            from feat import Detectorv1

            patched = []
            default = default_cache_dir()
            if self.cache_dir and os.path.abspath(self.cache_dir) != os.path.abspath(default or ""):
                cache_dir = self.cache_dir
                for mod in (feat_io, feat_detector):
                    if hasattr(mod, "get_resource_path"):
                        patched.append((mod, mod.get_resource_path))
                        mod.get_resource_path = lambda: cache_dir
            try:
                with warnings.catch_warnings():
                    # Its warning that RetinaFace gives no head pose: borfeo uses no pose.
                    warnings.filterwarnings("ignore", message="face_model='retinaface' does not regress")
                    return Detectorv1(face_model="retinaface", landmark_model=None, au_model=None,
                                      emotion_model="resmasknet", identity_model=None, gaze_model=None,
                                      device=device)
            finally:
                for mod, fn in patched:
                    mod.get_resource_path = fn

    def score(self, bgr: np.ndarray) -> EmotionResult:
        """The EmotionResult for one BGR frame: the configured face box, else the largest face py-feat finds."""
        from borfeo_ros.scoring.face_detect import clip_box, to_gray

        to_gray(bgr)  # validates dtype/shape
        if bgr.ndim != 3:
            raise ValueError("expected an HxWx3 BGR image, got shape %s" % (bgr.shape,))
        torch = self._torch
        det = self.detector
        bgr = np.ascontiguousarray(bgr)
        with torch.inference_mode():
            if self.face_box is not None:
                # Fixed box: no detection; crop exactly as py-feat crops for ResMaskNet.
                # (both live in feat.utils.image_operations; feat.utils does not re-export them)
                from feat.utils.image_operations import convert_image_to_tensor, extract_face_from_bbox_torch

                box = clip_box(self.face_box, bgr.shape)
                if box is None:
                    return no_face_result(self.name, self.version,
                                          "configured face_box %s lies outside the image" % (self.face_box,))
                x, y, w, h = self.face_box
                frames = convert_image_to_tensor(bgr, img_type="float32") / 255.0
                crop, _ = extract_face_from_bbox_torch(
                    frames, torch.tensor([[x, y, x + w, y + h]], dtype=torch.float32), expand_bbox=1.1, face_size=224)
            else:
                # convert_image_to_tensor (inside detect_faces) turns BGR numpy arrays into RGB itself.
                faces = det.detect_faces(bgr, face_size=112,
                                         face_detection_threshold=self.face_detection_threshold)[0]
                boxes = faces["boxes"]
                if boxes.numel() == 0 or bool(torch.isnan(boxes).all()):
                    return no_face_result(self.name, self.version, "no face found")
                areas = torch.nan_to_num((boxes[:, 2] - boxes[:, 0]) * (boxes[:, 3] - boxes[:, 1]), nan=-1.0)
                i = int(torch.argmax(areas))
                crop = faces["resmasknet_faces"][i:i + 1]
                x1, y1, x2, y2 = (float(v) for v in boxes[i])
                box = clip_box((int(round(x1)), int(round(y1)), int(round(x2 - x1)), int(round(y2 - y1))),
                               bgr.shape) or (0, 0, bgr.shape[1], bgr.shape[0])
            logits = det.emotion_detector.forward(crop.to(det.device))
            probs = torch.softmax(logits, 1)[0].double().cpu().numpy()
        # FEAT_EMOTION_COLUMNS = anger, disgust, fear, happiness, sadness, surprise, neutral (= EMOTIONS)
        return EmotionResult(scores=probs, face_found=True, face_box=box, backend=self.name, version=self.version)
