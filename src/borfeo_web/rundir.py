"""The console's look into a run directory: the trial records that the Trial message does not carry.

Every Trial message names its run directory and its image (msg/Trial.msg),
so the console never guesses which run a trial belongs to. The record in
trials.jsonl carries more (ratings; a compared trial's partner, people's
choices and the preference model's utility; the machine and human parts,
every timing); the loop writes and fsyncs it before publishing the message, so
when a message arrives its record is on disk. `TrialsTail` reads a run's
trials.jsonl from where its last read stopped: each trial costs one short
read, however long the run (the console re-read the whole file per trial
before, quadratic over a run). `TrialFeed` is what the web node does with a
trial message, without ROS, so it is tested and benchmarked on its own
(benchmarks/console_trial_cost.py).
"""

from __future__ import annotations

import json
import os
import threading
from typing import List, Optional

from borfeo_ros.run.trial_log import TRIALS

from .state import ConsoleState

# What the console takes from a record beyond the Trial message.
RECORD_FIELDS = ("image", "status", "failure", "failure_cause", "ratings", "partner", "comparisons", "preference",
                 "human", "machine", "timings")
# ... and what it takes of a trial it has no message for (read when it follows a run
# that had trials before it; best_objective and best_index it works out itself).
CATCH_UP_FIELDS = ("index", "emotion", "phase", "objective", "scores", "values", "face_found") + RECORD_FIELDS


class TrialsTail:
    """A run's trials.jsonl, read on from the end of the last complete line read.

    A line still being written (no newline yet) waits for the next read. A
    file that got shorter was rewritten (a resume drops a half-written last
    line): it is read again from the start, and its records come again."""

    def __init__(self, run_dir: str):
        self.run_dir = run_dir
        self.path = os.path.join(run_dir, TRIALS)
        self.offset = 0

    def read_new(self) -> List[dict]:
        """The records written since the last read (none when the file is not there yet)."""
        try:
            with open(self.path, "rb") as f:
                f.seek(0, os.SEEK_END)
                if f.tell() < self.offset:
                    self.offset = 0
                f.seek(self.offset)
                data = f.read()
        except FileNotFoundError:
            return []
        end = data.rfind(b"\n") + 1
        self.offset += end
        records = []
        for line in data[:end].split(b"\n"):
            if not line.strip():
                continue
            try:
                record = json.loads(line.decode("utf-8"))
            except (ValueError, UnicodeDecodeError):
                continue  # not a record (the run's own readers say which line and why)
            if isinstance(record, dict) and isinstance(record.get("index"), int):
                records.append(record)
        return records


class TrialFeed:
    """Trials into a ConsoleState: each from its message, with what its record adds.

    The state follows one run (ConsoleState.observe); `trial(t)` takes a trial as
    the web node makes it of a Trial message (with `run_dir` and `image`). The
    first time the state follows a run directory (a new picture of it: the
    state's generation), its trials.jsonl is read once from the start, so a
    console started mid-run, or a resumed run, shows the trials before it; from
    then on each trial reads only the lines written since its last read."""

    def __init__(self, state: ConsoleState):
        self.state = state
        self._lock = threading.Lock()
        self._tail: Optional[TrialsTail] = None
        self._generation = None

    def trial(self, trial: dict) -> bool:
        """Add one trial (a dict of the Trial message); False when it is another run's, not
        the one the console follows (it is not shown: two runs are never mixed)."""
        with self._lock:
            if not self.state.observe(trial):
                return False
            # The records first (those before this trial, the first time, and its own), then
            # the message: the trial list stays in the order the run wrote it.
            self._read(self.state.run_dir())
            return self.state.add_trial(trial)

    def follow(self, run_dir: Optional[str]) -> None:
        """Read what is new in trials.jsonl of `run_dir` if the state follows that run (call
        when borfeo/run_state names the run's directory)."""
        with self._lock:
            self._read(run_dir)

    def _read(self, run_dir):
        if not run_dir or run_dir != self.state.run_dir():
            return
        generation = self.state.generation()
        if self._tail is None or self._tail.run_dir != run_dir or self._generation != generation:
            self._tail, self._generation = TrialsTail(run_dir), generation
        for record in self._tail.read_new():
            self.state.add_record(run_dir, {k: record[k] for k in CATCH_UP_FIELDS if k in record})
