"""The rating study's state on disk: every answer in the ratings CSV the analysis reads, as it is given.

A study is an export folder (``export_stimuli``: manifest.csv, orders.csv,
stimuli/) and a responses folder, by default ``<export>/responses``:

* ``ratings.csv`` -- ``participant, stimulus, condition, target, rated, rating``,
  seven rows per face, exactly what ``analyze_ratings`` reads;
* ``attention.csv`` -- ``participant, check, rated, expected, rating, stimulus``,
  one row per instructed-response check ("set the <rated> scale to
  <expected>"), what ``analyze_ratings --attention`` reads;
* ``sessions.csv`` -- ``participant, event, time`` (``started``, ``finished``).

Each answer is appended, flushed and fsynced before it is acknowledged, so a
power cut loses at most the answer being given.  The state (who answered
what, who finished) is rebuilt from these files at start: a server can be
stopped and started again in the middle of a study.  A finished participant,
or a face already answered, is refused (:class:`Refused`), so nobody can
overwrite answers.

Plain Python (no aiohttp, no ROS); the web layer is ``borfeo_web.study``.
"""

from __future__ import annotations

import csv
import datetime
import os
from dataclasses import dataclass
from typing import Dict, List, Optional

import numpy as np

from borfeo_ros.analysis.studies.ratings_io import RATING_MAX, RATING_MIN, RatingsFileError, load_manifest
from borfeo_ros.emotions import EMOTIONS

RATINGS_HEADER = ["participant", "stimulus", "condition", "target", "rated", "rating"]
ATTENTION_HEADER = ["participant", "check", "rated", "expected", "rating", "stimulus"]
SESSIONS_HEADER = ["participant", "event", "time"]
DEFAULT_ATTENTION_EVERY = 10


class StudyError(ValueError):
    """The export folder cannot be run as a study; the message names the file."""


class Refused(Exception):
    """An answer or a start that is not accepted; ``status`` is the HTTP status to answer with."""

    def __init__(self, status: int, message: str):
        super().__init__(message)
        self.status = status
        self.message = message


@dataclass(frozen=True)
class Item:
    """One page of a participant's questionnaire: a face to rate, or an attention check on a face."""
    kind: str                   # "stimulus" | "attention"
    stimulus: str
    check: Optional[int] = None     # attention: 1, 2, ...
    rated: Optional[str] = None     # attention: the scale to set
    expected: Optional[int] = None  # attention: the value asked for


def _now():
    return datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%S.%fZ")


def read_orders(path):
    """{participant: [stimulus, ...] in presentation order} from orders.csv."""
    if not os.path.isfile(path):
        raise StudyError("%s: no such file (the export folder needs orders.csv)" % path)
    orders: Dict[str, List[tuple]] = {}
    with open(path, newline="", encoding="utf-8-sig") as f:
        reader = csv.DictReader(f)
        need = {"participant", "position", "stimulus"}
        if not need <= set(reader.fieldnames or ()):
            raise StudyError("%s: line 1: needs columns participant, position, stimulus" % path)
        for row in reader:
            try:
                pos = int(row["position"])
            except ValueError:
                raise StudyError("%s: line %d, column 'position': %r is not an integer"
                                 % (path, reader.line_num, row["position"])) from None
            orders.setdefault(row["participant"].strip(), []).append((pos, row["stimulus"].strip()))
    if not orders:
        raise StudyError("%s: no participants" % path)
    return {p: [s for _, s in sorted(v)] for p, v in orders.items()}


def plan(stimuli, participant, attention_every=DEFAULT_ATTENTION_EVERY, seed=0):
    """The participant's pages: their stimuli in order, an attention check after every ``attention_every``.

    A check shows the face just rated again and asks for one value on one
    scale (both drawn from (seed, participant, check number), so a plan is
    the same after a restart).  ``attention_every`` 0: no checks.
    """
    items = []
    k = 0
    for i, s in enumerate(stimuli, 1):
        items.append(Item("stimulus", s))
        if attention_every and i % attention_every == 0:
            k += 1
            code = [int(seed), k] + [ord(c) for c in participant]
            rng = np.random.default_rng(np.random.SeedSequence(code))
            items.append(Item("attention", s, check=k, rated=EMOTIONS[int(rng.integers(len(EMOTIONS)))],
                              expected=int(rng.integers(RATING_MIN + 1, RATING_MAX))))
    return items


def _append(path, header, rows):
    """Append rows (writing the header into a new file), flush and fsync."""
    new = not os.path.exists(path) or os.path.getsize(path) == 0
    with open(path, "a", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        if new:
            w.writerow(header)
        w.writerows(rows)
        f.flush()
        os.fsync(f.fileno())


def _read(path, header):
    if not os.path.exists(path):
        return []
    with open(path, newline="", encoding="utf-8") as f:
        reader = csv.DictReader(f)
        if reader.fieldnames is not None and list(reader.fieldnames) != header:
            raise StudyError("%s: line 1: expected the header %s, found %s"
                             % (path, ",".join(header), ",".join(reader.fieldnames)))
        return list(reader)


class ParticipantSessions:
    """Participant codes, starts and resumes, kept in a sessions file: what the Likert and the
    pairwise store share. A store has `plans` (code -> its items), `started`, `finished`,
    `sessions_path`, and says `_known(code)`, `_done(code, item)`, `_answer_count(code)` and
    `_total(code)` (faces rated of faces, pairs answered of pairs)."""

    def next_index(self, participant):
        """Index of the participant's first unanswered item (len(plan) when all are answered)."""
        for i, item in enumerate(self.plans[participant]):
            if not self._done(participant, item):
                return i
        return len(self.plans[participant])

    def progress(self, participant):
        """{participant, done, total, finished, item (the next page or pair, or None)}."""
        self._known(participant)
        i = self.next_index(participant)
        items = self.plans[participant]
        return dict(participant=participant, done=self._answer_count(participant), total=self._total(participant),
                    finished=participant in self.finished, item=items[i] if i < len(items) else None)

    def start_new(self):
        """Start the first participant nobody has started yet: only on an explicit choice of a new participant,
        since a code made up for someone who already answered splits their answers over two codes."""
        free = [p for p in sorted(self.plans) if p not in self.started and not self._answer_count(p)]
        if not free:
            raise Refused(409, "every participant code of this study has been used: ask the experimenter")
        return self.start(free[0])

    def start(self, participant):
        """Start or resume ``participant`` (their code, in any case)."""
        if participant is None or not str(participant).strip():
            raise Refused(400, "no participant code: give yours to continue, or choose a new participant")
        participant = str(participant).strip().upper()
        self._known(participant)
        if participant in self.finished:
            raise Refused(409, "participant %s has finished this study; their answers are kept and cannot be "
                          "changed" % participant)
        if participant not in self.started:
            _append(self.sessions_path, SESSIONS_HEADER, [(participant, "started", _now())])
            self.started.add(participant)
        return self.progress(participant)


class StudyStore(ParticipantSessions):
    """The study of one export folder, its responses on disk, and each participant's progress."""

    def __init__(self, export_dir, responses_dir=None, attention_every=DEFAULT_ATTENTION_EVERY, seed=0):
        self.export_dir = os.path.abspath(export_dir)
        if not os.path.isdir(self.export_dir):
            raise StudyError("%s: no such folder (give an export_stimuli output folder)" % export_dir)
        try:
            self.manifest = load_manifest(os.path.join(self.export_dir, "manifest.csv"))
        except RatingsFileError as e:
            raise StudyError(str(e)) from None
        self.key = {r.stimulus: r for r in self.manifest.itertuples()}
        self.orders = read_orders(os.path.join(self.export_dir, "orders.csv"))
        for p, stims in self.orders.items():
            unknown = [s for s in stims if s not in self.key]
            if unknown:
                raise StudyError("orders.csv: participant %s has stimuli not in manifest.csv: %s"
                                 % (p, ", ".join(unknown[:5])))
        for s, r in self.key.items():
            if not os.path.isfile(os.path.join(self.export_dir, r.image)):
                raise StudyError("manifest.csv: stimulus %s: image %s not found" % (s, r.image))
        if int(attention_every) < 0:
            raise StudyError("attention_every must be >= 0 (0: no attention checks), got %r" % attention_every)
        self.attention_every = int(attention_every)
        self.seed = int(seed)
        self.dir = os.path.abspath(responses_dir or os.path.join(self.export_dir, "responses"))
        os.makedirs(self.dir, exist_ok=True)
        self.ratings_path = os.path.join(self.dir, "ratings.csv")
        self.attention_path = os.path.join(self.dir, "attention.csv")
        self.sessions_path = os.path.join(self.dir, "sessions.csv")
        self.plans = {p: plan(s, p, self.attention_every, self.seed) for p, s in self.orders.items()}
        self._load()

    # -- state from disk ---------------------------------------------------------------------------
    def _load(self):
        self.rated: Dict[str, Dict[str, int]] = {p: {} for p in self.orders}   # participant -> stimulus -> n rows
        self.checked: Dict[str, set] = {p: set() for p in self.orders}
        self.started: set = set()
        self.finished: set = set()
        for row in _read(self.ratings_path, RATINGS_HEADER):
            p = row["participant"]
            if p not in self.rated:
                raise StudyError("%s: participant %r is not in orders.csv" % (self.ratings_path, p))
            self.rated[p][row["stimulus"]] = self.rated[p].get(row["stimulus"], 0) + 1
        for p, stims in self.rated.items():
            bad = [s for s, n in stims.items() if n != len(EMOTIONS)]
            if bad:
                raise StudyError("%s: participant %s has %s rows for stimulus %s (expected %d)"
                                 % (self.ratings_path, p, stims[bad[0]], bad[0], len(EMOTIONS)))
        for row in _read(self.attention_path, ATTENTION_HEADER):
            self.checked.setdefault(row["participant"], set()).add(int(row["check"]))
        for row in _read(self.sessions_path, SESSIONS_HEADER):
            (self.finished if row["event"] == "finished" else self.started).add(row["participant"])

    # -- progress ----------------------------------------------------------------------------------
    def _done(self, p, item):
        if item.kind == "stimulus":
            return item.stimulus in self.rated[p]
        return item.check in self.checked[p]

    def _answer_count(self, participant):
        return len(self.rated[participant])

    def _total(self, participant):
        return len(self.orders[participant])

    def _known(self, participant):
        if participant not in self.orders:
            raise Refused(404, "unknown participant code %r: use the code you were given (P01 ... %s)"
                          % (participant, max(self.orders)))

    # -- actions -----------------------------------------------------------------------------------
    def answer(self, participant, stimulus, ratings, kind="stimulus"):
        """Record the seven ratings of the participant's next page; returns their new progress.

        Only the participant's *next* page is accepted (in their order): a
        face answered before, or one ahead, is refused with 409.
        """
        self._known(participant)
        if participant in self.finished:
            raise Refused(409, "participant %s has finished; answers cannot be changed" % participant)
        if participant not in self.started:
            raise Refused(409, "participant %s has not started (consent first)" % participant)
        values = self._check_ratings(ratings)
        i = self.next_index(participant)
        items = self.plans[participant]
        if i >= len(items):
            raise Refused(409, "participant %s has answered every page; nothing more to answer" % participant)
        item = items[i]
        if item.kind != kind or item.stimulus != stimulus:
            done = any(it.kind == kind and it.stimulus == stimulus and self._done(participant, it) for it in items)
            raise Refused(409, "%s %s of participant %s %s" % (
                kind, stimulus, participant, "was answered already; answers cannot be changed" if done else
                "is not the next page (next: %s %s)" % (item.kind, item.stimulus)))
        if kind == "stimulus":
            r = self.key[stimulus]
            _append(self.ratings_path, RATINGS_HEADER,
                    [(participant, stimulus, r.condition, r.target, e, values[e]) for e in EMOTIONS])
            self.rated[participant][stimulus] = len(EMOTIONS)
        else:
            _append(self.attention_path, ATTENTION_HEADER,
                    [(participant, item.check, item.rated, item.expected, values[item.rated], stimulus)])
            self.checked[participant].add(item.check)
        if self.next_index(participant) >= len(items):
            _append(self.sessions_path, SESSIONS_HEADER, [(participant, "finished", _now())])
            self.finished.add(participant)
        return self.progress(participant)

    @staticmethod
    def _check_ratings(ratings):
        if not isinstance(ratings, dict):
            raise Refused(400, "ratings must be an object {emotion: 1..7}")
        missing = [e for e in EMOTIONS if e not in ratings]
        extra = [k for k in ratings if k not in EMOTIONS]
        if missing or extra:
            raise Refused(400, "ratings need exactly the seven emotions; missing: %s; unknown: %s"
                          % (", ".join(missing) or "-", ", ".join(map(str, extra)) or "-"))
        out = {}
        for e in EMOTIONS:
            v = ratings[e]
            if isinstance(v, bool) or not isinstance(v, int) or not RATING_MIN <= v <= RATING_MAX:
                raise Refused(400, "rating of %s must be an integer %d..%d, got %r" % (e, RATING_MIN, RATING_MAX, v))
            out[e] = v
        return out
