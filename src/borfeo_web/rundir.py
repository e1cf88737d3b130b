"""The console's look into a run directory: which one a run writes, and its trial records.

The Trial message carries the scores; the record in trials.jsonl carries
more (the saved image, ratings, the machine and human parts, why a trial
failed). The console reads the record after the trial message arrives (the
loop writes and fsyncs it before publishing).
"""

from __future__ import annotations

import os
from typing import Optional

from borfeo_ros.run.trial_log import RUN, TRIALS, read_trials

# What the console takes from a record beyond the Trial message.
RECORD_FIELDS = ("image", "status", "failure", "failure_cause", "ratings", "human", "machine", "timings")


def find_run_dir(root: str, emotion: str, since: float, slack: float = 5.0) -> Optional[str]:
    """The newest `<emotion>_<stamp>` run directory under `root` created after `since` - slack."""
    if not root or not os.path.isdir(root):
        return None
    best, best_time = None, None
    prefix = "%s_" % emotion
    for name in os.listdir(root):
        path = os.path.join(root, name)
        if not name.startswith(prefix) or not os.path.isfile(os.path.join(path, RUN)):
            continue
        created = os.path.getmtime(os.path.join(path, RUN))
        if created >= since - slack and (best_time is None or created > best_time):
            best, best_time = path, created
    return best


def trial_record(run_dir: str, index: int) -> Optional[dict]:
    """What trials.jsonl says about trial `index` (None if not written)."""
    if not run_dir or not os.path.isfile(os.path.join(run_dir, TRIALS)):
        return None
    trials, _ = read_trials(run_dir)
    for t in reversed(trials):
        if t.get("index") == index:
            return {k: t[k] for k in RECORD_FIELDS if k in t}
    return None
