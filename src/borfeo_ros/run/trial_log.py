"""The run directory: a durable record of every trial paid for.

    <root>/<emotion>_<YYYYmmdd-HHMMSS>/
        run.yaml        resolved configuration, robot file hash, scorer, versions, seed
        trials.jsonl    one self-describing JSON line per trial, fsynced as written
        images/         the scored frame of each trial (PNG)
        best.yaml       the best expression and the dissimilar top set (end of run)

A crash can leave a half-written last line: reading drops it and says so.
"""

import datetime
import os

import yaml

from ..files import write_shared_file
from .config import RunConfigError
from .trial_record import append_trial, read_trials_file, write_trials

TRIALS = "trials.jsonl"
RUN = "run.yaml"
BEST = "best.yaml"
IMAGES = "images"


def utc_now():
    """The current UTC time, ISO 8601 with microseconds."""
    return datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%S.%fZ")


class _PlainDumper(yaml.SafeDumper):
    """safe_dump without anchors: a list that appears twice in a record (a best's values
    as its pose and its trial's) is written twice, as a person reading the file expects."""

    def ignore_aliases(self, data):
        return True


def write_yaml_atomic(path, data):
    """Replace `path` with `data` as YAML, fsynced then renamed into place."""
    write_shared_file(path, lambda f: yaml.dump(data, f, Dumper=_PlainDumper, sort_keys=False,
                                                default_flow_style=None))


def read_trials(run_dir):
    """(trials, problem) of a run directory: every complete line; problem describes a dropped tail.

    A run without trials.jsonl yet has no trials; see trial_record.read_trials_file.
    """
    path = os.path.join(run_dir, TRIALS)
    if not os.path.exists(path):
        return [], None
    return read_trials_file(path)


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
    # A babble run (mode babble) has no emotion.
    missing = [k for k in ("emotion", "robot") if not data.get(k)
               and not (k == "emotion" and data.get("mode") == "babble")]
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
        """A RunLog in a new directory <emotion>_<stamp> under `root`, its run.yaml written from `config`."""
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
            write_trials(log.path, trials)
        return log, config, trials, problem

    def image_path(self, index, suffix=""):
        """The path of a trial's image, relative to the run directory."""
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
        append_trial(self.path, record)

    def update_config(self, **items):
        """Add or replace keys of run.yaml (what the run learned of itself while it ran)."""
        path = os.path.join(self.run_dir, RUN)
        with open(path) as f:
            config = yaml.safe_load(f) or {}
        config.update(items)
        write_yaml_atomic(path, config)

    def write_best(self, data):
        """Replace best.yaml with `data`."""
        write_yaml_atomic(os.path.join(self.run_dir, BEST), data)

    def write_text(self, name, text):
        """Replace the run directory's file `name` with `text`."""
        write_shared_file(os.path.join(self.run_dir, name), lambda f: f.write(text))
