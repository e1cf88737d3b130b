"""The pairwise rating study's state on disk: every choice in comparisons.csv as it is given.

A pairwise study is an export folder with ``pairs.csv``
(:func:`borfeo_ros.analysis.studies.pair_study.write_pair_design`) and a
responses folder, by default ``<export>/responses``:

* ``comparisons.csv`` -- ``participant, position, target, stimulus_a,
  stimulus_b, choice`` (``a``: the left photo looks more <target>, ``b``: the
  right one, ``tie``: about the same), what ``analyze_ratings --mode pairwise``
  reads;
* ``pair_sessions.csv`` -- ``participant, event, time``, as the Likert study's
  ``sessions.csv``, but a file of its own: the two kinds of study of one export
  share the responses folder and the participant codes, and a participant who
  finished the Likert study has not finished the pairwise one.

As :class:`borfeo_web.study_store.StudyStore` does for ratings: each answer
is appended, flushed and fsynced before it is acknowledged; the state is
rebuilt from the files at start; only a participant's *next* pair is
accepted, so a pair answered before (a second tab, a double tap, a page left
open from before a reload) is refused with 409 and a message, and nothing is
overwritten. The participant codes, ``start``/``start_new`` and the
progress have the Likert store's meaning, so the page's consent and resume
flow is the same.

Plain Python (no aiohttp, no ROS).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Dict

from borfeo_ros.analysis.studies.pair_study import COMPARISONS_HEADER, PAIRS_FILE, read_pairs
from borfeo_ros.analysis.studies.ratings_io import RatingsFileError, load_manifest

from .study_store import SESSIONS_HEADER, ParticipantSessions, Refused, StudyError, _append, _now, _read

SIDES = {"left": "a", "right": "b", "tie": "tie"}
PAIR_SESSIONS_FILE = "pair_sessions.csv"


@dataclass(frozen=True)
class PairItem:
    """One page of a pairwise questionnaire: two stimuli of one target, left (a) and right (b)."""
    position: int
    target: str
    stimulus_a: str
    stimulus_b: str
    kind: str = "pair"


class PairStore(ParticipantSessions):
    """The pairwise study of one export folder, its comparisons on disk, and each participant's progress."""

    mode = "pairwise"
    attention_every = 0

    def __init__(self, export_dir, responses_dir=None):
        self.export_dir = os.path.abspath(export_dir)
        if not os.path.isdir(self.export_dir):
            raise StudyError("%s: no such folder (give an export_stimuli output folder)" % export_dir)
        try:
            self.manifest = load_manifest(os.path.join(self.export_dir, "manifest.csv"))
            pairs = read_pairs(os.path.join(self.export_dir, PAIRS_FILE))
        except RatingsFileError as e:
            raise StudyError(str(e)) from None
        self.key = {r.stimulus: r for r in self.manifest.itertuples()}
        for s, r in self.key.items():
            if not os.path.isfile(os.path.join(self.export_dir, r.image)):
                raise StudyError("manifest.csv: stimulus %s: image %s not found" % (s, r.image))
        self.plans: Dict[str, list] = {}
        for row in pairs.sort_values(["participant", "position"]).itertuples():
            for s in (row.stimulus_a, row.stimulus_b):
                if s not in self.key:
                    raise StudyError("pairs.csv: participant %s, position %d: %s is not in manifest.csv"
                                     % (row.participant, row.position, s))
            if self.key[row.stimulus_a].target != self.key[row.stimulus_b].target:
                raise StudyError("pairs.csv: participant %s, position %d: %s and %s have different targets"
                                 % (row.participant, row.position, row.stimulus_a, row.stimulus_b))
            self.plans.setdefault(row.participant, []).append(
                PairItem(int(row.position), self.key[row.stimulus_a].target, row.stimulus_a, row.stimulus_b))
        if not self.plans:
            raise StudyError("pairs.csv: no participants")
        self.orders = self.plans                       # what the page's texts count ("faces" = pairs here)
        self.dir = os.path.abspath(responses_dir or os.path.join(self.export_dir, "responses"))
        os.makedirs(self.dir, exist_ok=True)
        self.comparisons_path = os.path.join(self.dir, "comparisons.csv")
        self.ratings_path = self.comparisons_path      # the file to analyse, as the Likert store names it
        self.sessions_path = os.path.join(self.dir, PAIR_SESSIONS_FILE)
        self._load()

    def _load(self):
        self.answered: Dict[str, set] = {p: set() for p in self.plans}
        self.started, self.finished = set(), set()
        for row in _read(self.comparisons_path, COMPARISONS_HEADER):
            p = row["participant"]
            if p not in self.answered:
                raise StudyError("%s: participant %r is not in pairs.csv" % (self.comparisons_path, p))
            pos = int(row["position"])
            if pos in self.answered[p]:
                raise StudyError("%s: participant %s answered position %d twice" % (self.comparisons_path, p, pos))
            self.answered[p].add(pos)
        for row in _read(self.sessions_path, SESSIONS_HEADER):
            (self.finished if row["event"] == "finished" else self.started).add(row["participant"])

    def _done(self, participant, item):
        return item.position in self.answered[participant]

    def _answer_count(self, participant):
        return len(self.answered[participant])

    def _total(self, participant):
        return len(self.plans[participant])

    def _known(self, participant):
        if participant not in self.plans:
            raise Refused(404, "unknown participant code %r: use the code you were given (P01 ... %s)"
                          % (participant, max(self.plans)))

    def answer(self, participant, position, stimulus_a, stimulus_b, choice):
        """Record the choice ("left", "right" or "tie") for the participant's next pair; returns their progress.

        The pair is named by its position and both stimuli, so a page that
        shows an old pair is refused (409: answered already, or not the next
        pair), as is any answer after the participant finished.
        """
        self._known(participant)
        if participant in self.finished:
            raise Refused(409, "participant %s has finished; answers cannot be changed" % participant)
        if participant not in self.started:
            raise Refused(409, "participant %s has not started (consent first)" % participant)
        if choice not in SIDES:
            raise Refused(400, "choice must be left, right or tie, got %r" % (choice,))
        try:
            if isinstance(position, bool) or isinstance(position, float) and not float(position).is_integer():
                raise TypeError(position)
            position = int(position)
        except (TypeError, ValueError):
            raise Refused(400, "position must be an integer, got %r" % (position,)) from None
        items = self.plans[participant]
        i = self.next_index(participant)
        if i >= len(items):
            raise Refused(409, "participant %s has answered every pair; nothing more to answer" % participant)
        item = items[i]
        if (position, stimulus_a, stimulus_b) != (item.position, item.stimulus_a, item.stimulus_b):
            if position in self.answered[participant]:
                raise Refused(409, "pair %d of participant %s was answered already; answers cannot be changed"
                              % (position, participant))
            raise Refused(409, "pair %s of participant %s is not the next pair (next: pair %d)"
                          % (position, participant, item.position))
        _append(self.comparisons_path, COMPARISONS_HEADER,
                [(participant, item.position, item.target, item.stimulus_a, item.stimulus_b, SIDES[choice])])
        self.answered[participant].add(item.position)
        if self.next_index(participant) >= len(items):
            _append(self.sessions_path, SESSIONS_HEADER, [(participant, "finished", _now())])
            self.finished.add(participant)
        return self.progress(participant)
