"""Where `record:=true` puts a run's rosbag: into the run directory, as run.bag.

The launch file cannot know the run directory: the optimizer makes it when
the run starts (``<runs_root>/<emotion>_<stamp>/``). So the recorder starts
rosbag at once, writing to ``<runs_root>/bags/<emotion>_<stamp>.bag`` (nothing
of the run's start is missed), watches runs_root for the run directory made
while it records (or the ``resume`` directory it was given), and when that
run ends (its summary.md is written, the optimizer's last file) or the
recorder is shut down, closes the bag and moves it to ``<run dir>/run.bag``.
A recording during which no run, or more than one, started stays in bags/.
An actionlib server (no emotion) gets one bag per goal this way.

ROS-free: the node (nodes/run_recorder) runs rosbag and calls these.
"""

import datetime
import os
import shutil

from borfeo_ros.run.trial_log import RUN

BAG_NAME = "run.bag"
BAGS_DIR = "bags"
# The optimizer writes summary.md last, when a run has ended (docs/running.md: the run directory).
END_FILE = "summary.md"


def staging_path(runs_root, emotion, now=None):
    """A new ``<runs_root>/bags/<emotion>_<YYYYmmdd-HHMMSS>[_k].bag`` (the folder is made)."""
    now = now or datetime.datetime.now()
    folder = os.path.join(runs_root, BAGS_DIR)
    os.makedirs(folder, exist_ok=True)
    base = os.path.join(folder, "%s_%s" % (emotion or "server", now.strftime("%Y%m%d-%H%M%S")))
    path, k = base + ".bag", 1
    while os.path.exists(path) or os.path.exists(path + ".active"):
        k += 1
        path = "%s_%d.bag" % (base, k)
    return path


def _mtime(path):
    try:
        return os.stat(path).st_mtime
    except OSError:
        return None


class RunWatch:
    """The run directories started (and ended) under runs_root since ``since`` (a time.time())."""

    def __init__(self, runs_root, since, resume_dir=""):
        self.runs_root = runs_root
        self.since = since
        self.resume_dir = os.path.abspath(resume_dir) if resume_dir else ""

    def started(self):
        """Run directories whose run.yaml was written since ``since``, plus the resumed one."""
        found = []
        if self.resume_dir and os.path.isfile(os.path.join(self.resume_dir, RUN)):
            found.append(self.resume_dir)
        try:
            names = sorted(os.listdir(self.runs_root))
        except OSError:
            names = []
        for name in names:
            path = os.path.join(self.runs_root, name)
            t = _mtime(os.path.join(path, RUN))
            if t is not None and t >= self.since and path not in found:
                found.append(path)
        return found

    def run_dir(self):
        """The one run directory of this recording, or None (none yet, or several)."""
        started = self.started()
        return started[0] if len(started) == 1 else None

    def ended(self, run_dir):
        """Whether `run_dir` wrote its end file since ``since``."""
        t = _mtime(os.path.join(run_dir, END_FILE))
        return t is not None and t >= self.since


def place_bag(bag_path, run_dir):
    """Move a closed bag (or, if rosbag was killed, its .active file) into run_dir.

    Returns the new path: ``run.bag``, ``run_2.bag`` ... (a resumed run keeps
    each session's bag); None when there is no bag file to move.
    """
    source = bag_path if os.path.exists(bag_path) else bag_path + ".active"
    if not os.path.exists(source):
        return None
    stem, ext = os.path.splitext(BAG_NAME)
    suffix = ".active" if source.endswith(".active") else ""
    target, k = os.path.join(run_dir, BAG_NAME + suffix), 1
    while os.path.exists(target):
        k += 1
        target = os.path.join(run_dir, "%s_%d%s%s" % (stem, k, ext, suffix))
    shutil.move(source, target)
    return target
