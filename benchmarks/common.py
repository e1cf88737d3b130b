"""Shared pieces of the benchmark scripts (not a test; no ROS).

* `single_thread()`: one BLAS/OpenMP/OpenCV/torch thread, set before the heavy
  imports (the machine has 2 cores shared with other work).
* `BlackBox`: the simulated robot as the optimizers see it: actuator values
  -> simulated face (one 640x480 frame, camera noise drawn from a
  per-evaluation seed) -> emotion scorer -> the target emotion's probability.
* `machine()`: nproc, CPU model and RAM for the reports.
"""

import datetime
import os
import platform
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SRC = os.path.join(ROOT, "src")
if SRC not in sys.path:
    sys.path.insert(0, SRC)

THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMEXPR_NUM_THREADS")


def single_thread():
    """Limit every numeric library to one thread (call before importing numpy users)."""
    for var in THREAD_VARS:
        os.environ[var] = "1"
    try:
        import cv2
        cv2.setNumThreads(1)
    except ImportError:
        pass
    try:
        import torch
        torch.set_num_threads(1)
        torch.set_num_interop_threads(1)
    except (ImportError, RuntimeError):   # interop threads can only be set once
        pass


# The camera the benchmarks film with: the same defaults as the simulated
# camera of the ROS simulation (nodes/sim_nikola: ~image_noise 2.0,
# ~lighting_jitter 0.02, ~head_motion 0.0). Sensor noise alone already makes
# the scorer's answer for one pose vary by +-0.05..0.15 between frames.
DEFAULT_CAMERA = {"noise": 2.0, "lighting_jitter": 0.02, "head_motion": 0.0}


def robot_and_space(space_name="symmetric", antagonists="signed"):
    """config/nikola.yaml and its parameter space."""
    from borfeo_ros.robot.robot_file import load_robot
    from borfeo_ros.robot.space import ParameterSpace
    robot = load_robot(os.path.join(ROOT, "config", "nikola.yaml"))
    return robot, ParameterSpace(robot, space_name, antagonists)


def expression_library(robot):
    """config/expressions.yaml's library for robot (the prototypes)."""
    from borfeo_ros.robot.expressions import ExpressionLibrary
    return ExpressionLibrary(robot, os.path.join(ROOT, "config", "expressions.yaml"))


class BlackBox:
    """values (35) -> simulated frame -> scorer -> scores; counts its evaluations."""

    def __init__(self, camera=None, backend="minixception", space_name="symmetric", lock_face_box=False,
                 face_config=None):
        from borfeo_ros.scoring import make_backend
        from borfeo_ros.simface import FaceRenderer
        self.camera = dict(DEFAULT_CAMERA, **(camera or {}))
        self.robot, self.space = robot_and_space(space_name)
        # face_config: a face file or its dict (None: config/nikola_face.yaml), e.g. one with a twin as its base face
        self.face = FaceRenderer(self.robot, face_config, **self.camera)
        self.backend = make_backend(backend, num_threads=1)
        self.face_box = None
        if lock_face_box:
            # As a fixed-head robot's run can: the box the detector finds on the
            # neutral face before the run, used for every frame after it.
            r = self.backend.score(self.face.render(list(self.robot.neutral), seed=1))
            if not r.face_found:
                raise RuntimeError("no face found on the neutral frame: cannot lock the face box")
            self.face_box = [int(v) for v in r.face_box]
            self.backend = make_backend(backend, num_threads=1, face_box=self.face_box)
        self.backend_name = "%s %s" % (self.backend.name, getattr(self.backend, "version", ""))
        self.n_evaluations = 0
        self.wear = None

    def wear_out(self, amount, seed=0):
        """A robot whose actuators wore: every actuator -> AU gain of the
        simulated face times a factor drawn uniformly from [1 - amount, 1 + amount / 2]
        (seeded; the same for every run). Returns the factors."""
        f = self.face.actuation.wear_out(amount, seed)
        self.wear = {"amount": float(amount), "seed": int(seed), "factors": [round(float(k), 3) for k in f]}
        return f

    def scores(self, values, seed):
        """(7 scores, face_found) for one frame of `values` rendered with `seed`."""
        frame = self.face.render(list(values), seed=int(seed))
        r = self.backend.score(frame)
        self.n_evaluations += 1
        return r.scores, bool(r.face_found)

    def objective(self, values, emotion, seed, kind="target"):
        """(objective, face_found); objective is None when no face was found."""
        from borfeo_ros.run.objective import objective_value
        s, found = self.scores(values, seed)
        return (objective_value(s, emotion, kind) if found else None), found


def _run(cmd):
    try:
        return subprocess.run(cmd, capture_output=True, text=True, timeout=10).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return ""


def machine():
    """What the numbers were measured on."""
    model = ""
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    model = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    mem_gib = None
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemTotal:"):
                    mem_gib = round(int(line.split()[1]) / 1024.0 / 1024.0, 1)
    except OSError:
        pass
    os_name = platform.platform()
    try:
        with open("/etc/os-release") as f:
            for line in f:
                if line.startswith("PRETTY_NAME="):
                    os_name = line.split("=", 1)[1].strip().strip('"')
    except OSError:
        pass
    return {"nproc": os.cpu_count(), "cpu": model, "ram_gib": mem_gib, "os": os_name,
            "python": platform.python_version(),
            "date": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
            "git": _run(["git", "-C", ROOT, "rev-parse", "--short", "HEAD"])}


def versions(*modules):
    """{module: its __version__} of each importable module, None for the others."""
    out = {}
    for name in modules:
        try:
            mod = __import__(name)
            out[name] = getattr(mod, "__version__", "?")
        except ImportError:
            out[name] = None
    return out


def pct(a, q):
    """The q-th percentile of a."""
    import numpy as np
    return float(np.percentile(np.asarray(a, dtype=float), q))


def parse_variant(spec):
    """'borfeo:kappa=1.0,n_initial=20' -> ('borfeo', {'kappa': 1.0, 'n_initial': 20});
    values are JSON where they parse as JSON, else strings."""
    import json
    name, _, rest = spec.partition(":")
    kwargs = {}
    for item in filter(None, rest.split(",")):
        k, _, v = item.partition("=")
        try:
            v = json.loads(v)
        except ValueError:
            pass
        kwargs[k.strip()] = v
    return name.strip(), kwargs


def make_borfeo(space, **kwargs):
    """The optimizer as optimize.launch sets it up (RunConfig's defaults), with
    `kwargs` on top: `borfeo:key=value` variants pass their settings here
    (e.g. gp_prior=none,gp_prior_until=0: the default before 2026-12-15; a
    variant that was not kept, e.g. acq_func=LogEI: proposers.make_optimizer)."""
    from borfeo_ros.run.config import RunConfig
    from proposers import make_optimizer
    return make_optimizer(space, **dict(RunConfig().optimizer_options(), **kwargs))
