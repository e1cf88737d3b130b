"""The run directory: a durable record of every trial paid for.

    <root>/<emotion>_<YYYYmmdd-HHMMSS>/
        run.yaml        resolved configuration, robot file hash, scorer, versions, seed
        trials.jsonl    one self-describing JSON line per trial, fsynced as written
        images/         the scored frame of each trial (PNG)
        best.yaml       the best expression and the dissimilar top set (end of run)

A crash can leave a half-written last line: reading drops it and says so.
"""

import datetime
import json
import os

import yaml

from .files import write_shared_file
from .run_config import RunConfigError

TRIALS = "trials.jsonl"
RUN = "run.yaml"
BEST = "best.yaml"
IMAGES = "images"


def utc_now():
    return datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%S.%fZ")


def write_yaml_atomic(path, data):
    write_shared_file(path, lambda f: yaml.safe_dump(data, f, sort_keys=False, default_flow_style=None))


def read_trials(run_dir):
    """(trials, problem): every complete line; problem describes a dropped tail."""
    path = os.path.join(run_dir, TRIALS)
    if not os.path.exists(path):
        return [], None
    with open(path, "rb") as f:
        raw = f.read()
    trials, problem = [], None
    lines = raw.split(b"\n")
    for n, line in enumerate(lines, 1):
        if not line.strip():
            continue
        try:
            record = json.loads(line.decode("utf-8"))
            if not isinstance(record, dict) or "index" not in record:
                raise ValueError("not a trial record")
        except (ValueError, UnicodeDecodeError) as e:
            if n == len(lines) or (n == len(lines) - 1 and not lines[-1].strip()):
                problem = "line %d of %s is half-written (%s); dropped" % (n, path, e)
                break
            raise ValueError("%s: line %d is corrupt: %s" % (path, n, e)) from None
        trials.append(record)
    return trials, problem


def read_run_config(run_dir):
    """A borfeo run's run.yaml as a mapping; RunConfigError saying what is wrong."""
    path = os.path.join(run_dir, RUN)
    if not os.path.isfile(path):
        raise RunConfigError("%s is not a borfeo run (no %s)" % (run_dir, RUN))
    try:
        with open(path) as f:
            data = yaml.safe_load(f)
    except (OSError, yaml.YAMLError) as e:
        raise RunConfigError("%s: not readable YAML: %s" % (path, e)) from None
    if not isinstance(data, dict):
        raise RunConfigError("%s: expected a mapping of settings, got %s" % (path, type(data).__name__))
    missing = [k for k in ("emotion", "robot") if not data.get(k)]
    if missing:
        raise RunConfigError("%s: not a borfeo run (no %s)" % (path, ", ".join(missing)))
    return data


class RunLog:
    """Appends trials durably; `open_new` or `resume` it, never both."""

    def __init__(self, run_dir):
        self.run_dir = run_dir
        self.path = os.path.join(run_dir, TRIALS)
        os.makedirs(os.path.join(run_dir, IMAGES), exist_ok=True)

    @classmethod
    def open_new(cls, root, emotion, config):
        stamp = datetime.datetime.now().strftime("%Y%m%d-%H%M%S")
        base = os.path.join(root, "%s_%s" % (emotion, stamp))
        run_dir, k = base, 1
        while os.path.exists(run_dir):
            k += 1
            run_dir = "%s_%d" % (base, k)
        os.makedirs(run_dir)
        log = cls(run_dir)
        write_yaml_atomic(os.path.join(run_dir, RUN), config)
        return log

    @classmethod
    def resume(cls, run_dir):
        """(log, config, trials, problem) of an existing run; repairs a torn tail."""
        if not os.path.isfile(os.path.join(run_dir, RUN)):
            raise ValueError("%s is not a run directory (no %s)" % (run_dir, RUN))
        with open(os.path.join(run_dir, RUN)) as f:
            config = yaml.safe_load(f) or {}
        trials, problem = read_trials(run_dir)
        log = cls(run_dir)
        if problem:
            # Rewrite the file without the torn line so appends stay line-aligned.
            tmp = log.path + ".repair"
            with open(tmp, "w") as f:
                for t in trials:
                    f.write(json.dumps(t, sort_keys=True) + "\n")
                f.flush()
                os.fsync(f.fileno())
            os.replace(tmp, log.path)
        return log, config, trials, problem

    def image_path(self, index, suffix=""):
        return os.path.join(IMAGES, "trial_%04d%s.png" % (index, suffix))

    def save_image(self, index, bgr):
        """Write the scored frame; returns its path relative to the run directory."""
        import cv2
        rel = self.image_path(index)
        full = os.path.join(self.run_dir, rel)
        if not cv2.imwrite(full, bgr):
            raise OSError("could not write %s" % full)
        return rel

    def append(self, record):
        """Write one trial line and make it durable before returning."""
        line = json.dumps(record, sort_keys=True, allow_nan=False) + "\n"
        with open(self.path, "a") as f:
            f.write(line)
            f.flush()
            os.fsync(f.fileno())

    def write_best(self, data):
        write_yaml_atomic(os.path.join(self.run_dir, BEST), data)

    def write_text(self, name, text):
        write_shared_file(os.path.join(self.run_dir, name), lambda f: f.write(text))
