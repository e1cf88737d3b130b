"""A py-feat weight cache with RANDOM weights, in huggingface_hub's layout.

py-feat's weights live on the Hugging Face hub, unreachable here. This builds
RetinaFace-R34 and ResMaskNet from py-feat's own classes, randomly
initialised, and stores them under the file names Detectorv1 loads, so the
real loading and inference path can run: in the py-feat tests, and for
latency figures (benchmarks/scorer_latency.py --pyfeat-random-weights).
The scores it gives mean nothing. Needs the py-feat venv (.venv-pyfeat).
"""

import hashlib
import json
import os

import torch

RETINA_COMMIT = "1111111111111111111111111111111111111111"
RESMASK_COMMIT = "2222222222222222222222222222222222222222"


# --------------------------------------------------------------------------- the cache


def _put(cache, repo_id, commit, filename, write):
    """Store one file as huggingface_hub does: a blob named by its hash, linked from the snapshot."""
    folder = os.path.join(cache, "models--" + repo_id.replace("/", "--"))
    os.makedirs(os.path.join(folder, "blobs"), exist_ok=True)
    os.makedirs(os.path.join(folder, "refs"), exist_ok=True)
    os.makedirs(os.path.join(folder, "snapshots", commit), exist_ok=True)
    tmp = os.path.join(folder, "blobs", "incoming")
    write(tmp)
    h = hashlib.sha256()
    with open(tmp, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    blob = os.path.join(folder, "blobs", h.hexdigest())
    os.replace(tmp, blob)
    link = os.path.join(folder, "snapshots", commit, filename)
    os.symlink(os.path.join("..", "..", "blobs", h.hexdigest()), link)
    with open(os.path.join(folder, "refs", "main"), "w") as f:
        f.write(commit)  # no newline: huggingface_hub reads the ref verbatim
    return link


def _retinaface_state():
    """RetinaFace-R34, random init, built by py-feat's own wrapper (pretrained=None: no download).

    The classification head is then set to say "face" with high confidence at
    every anchor of the coarsest FPN level (256 and 512 px anchors, stride 32)
    and "no face" at the finer ones, and the box head to output the anchors
    themselves, so that the detector path finds faces deterministically; every
    other layer stays random.
    """
    from feat.face_detectors.Retinaface.Retinaface_test import Retinaface

    net = Retinaface(device="cpu", pretrained=None).net
    with torch.no_grad():
        convs = list(net.ClassHead._convs)
        for level, conv in enumerate(convs):
            face = 6.0 if level == len(convs) - 1 else -6.0
            conv.weight.zero_()
            conv.bias.copy_(torch.tensor([-face, face]).repeat(conv.bias.numel() // 2))
        for conv in net.BboxHead._convs:
            conv.weight.zero_()
            conv.bias.zero_()
    return {k: v.detach().clone().contiguous() for k, v in net.state_dict().items()}


def _resmasknet_state(num_classes=7):
    """ResMaskNet built as Detectorv1 builds it (ResMasking + Dropout/Linear head), random init."""
    import torch.nn as nn
    from feat.emo_detectors.ResMaskNet.resmasknet_test import ResMasking

    net = ResMasking("", in_channels=3)
    net.fc = nn.Sequential(nn.Dropout(0.4), nn.Linear(512, num_classes))
    return {k: v.detach().clone() for k, v in net.state_dict().items()}


def write_random_cache(cache):
    """Fill the folder `cache`; returns {"cache", "retinaface", "resmasknet"} (the saved state dicts)."""
    from safetensors.torch import save_file

    torch.manual_seed(0)
    retina = _retinaface_state()
    resmask = _resmasknet_state()
    _put(cache, "py-feat/retinaface_r34", RETINA_COMMIT, "model.safetensors",
         lambda p: save_file(retina, p))
    _put(cache, "py-feat/resmasknet", RESMASK_COMMIT, "config.json",
         lambda p: open(p, "w").write(json.dumps({"in_channels": 3, "num_classes": 7})))
    _put(cache, "py-feat/resmasknet", RESMASK_COMMIT, "ResMaskNet_Z_resmasking_dropout1_rot30.pth",
         lambda p: torch.save({"net": resmask}, p))
    return {"cache": cache, "retinaface": retina, "resmasknet": resmask}
