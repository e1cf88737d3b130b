"""What the console shows: one thread-safe picture of the run, fed from ROS callbacks.

The web node's subscribers (trials, actuator state, scores, camera, the
run's state, the rating request, the comparison request) write into a ConsoleState;
the pages read it through `snapshot()` (GET /api/state, and the first event
of every event stream) and `live()` plus `trials_since()` (the later events).
Every write calls `on_change(kind)`; the server coalesces those into events.
Nothing here knows about ROS or aiohttp, so it is tested on its own.

The state follows one run, named by its directory: a trial names its run's
directory (the Trial message carries it), and a trial of another run is not
taken, so two runs that overlap are never mixed. Trials are appended and
found by index, and the best three are kept as trials come, so a trial costs
the same at the end of a long run as at its start.
"""

from __future__ import annotations

import math
import re
import threading
import time
from typing import Callable, Dict, List, Optional

from borfeo_ros.emotions import EMOTIONS

# A run's states, as borfeo/run_state says them (borfeo_wiring.run_state).
ACTIVE = ("starting", "running", "cancelling", "writing_report")
ENDED = ("done", "cancelled", "failed")
RUN_STATES = ("idle",) + ACTIVE + ENDED
N_BEST = 3
# A list longer than this in a message (the library's 45 names) is cut to it and a count.
LIST_KEEP = 8
_LIST = re.compile(r"(?:[\w.@/-]+, ){%d,}[\w.@/-]+" % LIST_KEEP)


def _finite(x):
    return None if x is None or (isinstance(x, float) and math.isnan(x)) else float(x)


def shorten_lists(message: str, keep: int = LIST_KEEP) -> str:
    """`message` with every comma-separated list of more than `keep` names cut to its first
    `keep` and how many more ("a, b, ... and 37 more")."""
    def cut(match):
        names = match.group(0).split(", ")
        if len(names) <= keep:
            return match.group(0)
        return "%s ... and %d more" % (", ".join(names[:keep]), len(names) - keep)
    return _LIST.sub(cut, message or "")


class ConsoleState:
    def __init__(self, clock: Callable[[], float] = time.time,
                 on_change: Callable[[str], None] = lambda kind: None):
        self._clock = clock
        self.on_change = on_change
        self._lock = threading.Lock()
        self._run = {"status": "idle", "emotion": None, "n_trials": None, "started": None,
                     "ended": None, "message": "", "run_dir": None, "source": None, "best": None,
                     "report": None}
        self._trials: List[dict] = []
        self._by_index: Dict[int, int] = {}   # trial index -> its place in _trials
        self._heard: set = set()              # indexes of trials that came as a message
        self._arrivals: List[float] = []      # when each of those came (the time left)
        self._best: List[dict] = []           # the N_BEST best ok trials, best first
        self._best_objectives: Dict[int, float] = {}   # their objectives when they were ranked
        self._best_seen = None                # (objective, index) of the best ok trial so far
        self._actuator: Optional[dict] = None
        self._scores: Optional[dict] = None
        self._ratings: dict = {"awaiting": False, "trial": None}
        self._comparison: dict = {"awaiting": False}
        self._comparison_deadline: Optional[float] = None
        self._rater_page: Optional[str] = None   # what the run asks raters for: /rate, /compare
        self._error: Optional[dict] = None
        self._robot_error = ""    # the bridge's last_error as last seen: a new one is an event
        self._rating_deadline: Optional[float] = None
        self._links: dict = {}
        self._camera = {"seq": 0, "stamp": None, "jpeg": None, "rate_hz": None}
        self._camera_times: List[float] = []
        self._generation = 0    # +1 per run: a page that saw another run reloads the trial list

    # -- writes (from ROS threads) -------------------------------------------------------------
    def _changed(self, kind):
        self.on_change(kind)

    def run_started(self, emotion: str, n_trials: Optional[int], source: str) -> None:
        """A new run begins (its first trials are under way)."""
        with self._lock:
            self._start(emotion, n_trials, source, "running")
        self._changed("run")

    def _start(self, emotion, n_trials, source, status):
        self._run = {"status": status, "emotion": emotion, "n_trials": n_trials,
                     "started": self._clock(), "ended": None, "message": "", "run_dir": None,
                     "source": source, "best": None, "report": None}
        self._trials, self._by_index, self._heard, self._arrivals = [], {}, set(), []
        self._best, self._best_objectives, self._best_seen = [], {}, None
        self._error = None
        self._rater_page = None
        self._generation += 1

    def run_update(self, status: str, **fields) -> None:
        """The run's state (borfeo/run_state): `status` one of RUN_STATES, and what is known
        of emotion, n_trials, source, run_dir, message, best ({index, objective, rule}) and
        report (the index.html path). "starting", an active state after an ended run, or an
        active state naming another run directory than the one followed, is a new run; a
        field given as None is left as it was."""
        if status not in RUN_STATES:
            raise ValueError("run status must be one of %s, got %r" % (", ".join(RUN_STATES), status))
        with self._lock:
            other_dir = (status in ACTIVE and fields.get("run_dir") is not None
                         and self._run["run_dir"] not in (None, fields["run_dir"]))
            if status == "starting" or other_dir or (status in ACTIVE and self._run["status"] not in ACTIVE):
                self._start(fields.get("emotion"), fields.get("n_trials"), fields.get("source"), status)
            self._run.update({k: v for k, v in fields.items() if v is not None}, status=status)
            if status in ENDED:
                self._run["ended"] = self._run["ended"] or self._clock()
                if status == "failed" and fields.get("message"):
                    self._set_error(fields["message"], "run")
        self._changed("run")

    def run_ended(self, status: str, message: str = "", run_dir: Optional[str] = None) -> None:
        self.run_update(status, message=message, run_dir=run_dir)

    def _set_error(self, message, source, trial=None):
        """The last error, with when it happened (time, and the trial under way)."""
        if trial is None and self._run["status"] in ACTIVE:
            trial = len(self._trials)
        self._error = {"message": shorten_lists(message), "source": source, "time": self._clock(), "trial": trial}

    def set_run_dir(self, run_dir: str) -> None:
        with self._lock:
            self._run["run_dir"] = run_dir
        self._changed("run")

    def observe(self, trial: dict) -> bool:
        """Whether `trial` (a dict with `run_dir`, or None: the run followed) is of the run this
        state follows; a trial when no run is going on starts following its run (one started
        before this console, or whose start it missed), and the first trial that names the
        directory of a run not yet known to have one gives it. False: another run's trial."""
        with self._lock:
            return self._observe(trial.get("emotion"), trial.get("run_dir"))

    def _observe(self, emotion, run_dir):
        if self._run["status"] not in ACTIVE:
            self._start(emotion, None, "observed", "running")
        if run_dir and self._run["run_dir"] is None:
            self._run["run_dir"] = run_dir
        return not run_dir or run_dir == self._run["run_dir"]

    def add_trial(self, trial: dict) -> bool:
        """A finished trial, as its message says it: index, phase, objective, best_objective,
        best_index, scores, values, image (relative to the run directory), run_dir (the
        run's; None: the run followed) and n_trials (the run's budget, taken when the console
        did not see the run start). False (and not taken): another run's trial, see `observe`."""
        t = dict(trial)
        run_dir = t.pop("run_dir", None)
        n_trials = t.pop("n_trials", None)
        if t.get("image") is None:
            t.pop("image", None)      # no frame saved, or an optimizer that does not say it
        t["objective"] = _finite(t.get("objective"))
        t["best_objective"] = _finite(t.get("best_objective"))
        with self._lock:
            if not self._observe(t.get("emotion"), run_dir):
                return False
            if self._run["n_trials"] is None and n_trials:
                self._run["n_trials"] = n_trials
            if t["index"] not in self._heard:
                self._heard.add(t["index"])
                self._arrivals.append(self._clock())
            self._put(t)
            self._trial_outcome(t)
        self._changed("trial")
        return True

    def add_record(self, run_dir: str, record: dict) -> bool:
        """What trials.jsonl of `run_dir` says of a trial (rundir.TrialFeed reads it): added to
        the trial its message brought, or a trial of its own when no message did (one before
        this console followed the run), with the best so far worked out here. False: not the
        run followed."""
        t = dict(record)
        if "objective" in t:
            t["objective"] = _finite(t["objective"])
        with self._lock:
            if run_dir != self._run["run_dir"] or self._run["status"] not in ACTIVE:
                return False
            if t["index"] not in self._by_index:
                best = self._best_seen
                if t.get("status", "ok") == "ok" and t.get("objective") is not None and (
                        best is None or t["objective"] > best[0]):
                    best = (t["objective"], t["index"])
                t.setdefault("best_objective", best[0] if best else None)
                t.setdefault("best_index", best[1] if best else 0)
                self._put(t)
                self._trial_outcome(t)
            else:
                self._put(t)
        self._changed("trial")
        return True

    def _put(self, t):
        """Add trial `t` or update the trial of its index; keep the best few and the best so far."""
        index = t["index"]
        place = self._by_index.get(index)
        if place is None:
            self._by_index[index] = len(self._trials)
            self._trials.append(t)
            current = t
        else:
            current = self._trials[place]
            current.update(t)
        ok = current.get("status", "ok") == "ok" and current.get("objective") is not None
        if ok and (self._best_seen is None or current["objective"] > self._best_seen[0]):
            self._best_seen = (current["objective"], index)
        kept = [b for b in self._best if b["index"] != index]
        if len(kept) < len(self._best) and (not ok or current["objective"] < self._best_objective_of(index)):
            # One of the best got worse: the next best may be any trial.
            candidates = [x for x in self._trials if x.get("status", "ok") == "ok" and x.get("objective") is not None]
        else:
            candidates = kept + ([current] if ok else [])
        candidates.sort(key=lambda x: (-x["objective"], self._by_index[x["index"]]))
        self._best = candidates[:N_BEST]
        self._best_objectives = {b["index"]: b["objective"] for b in self._best}

    def _best_objective_of(self, index):
        return self._best_objectives.get(index, float("-inf"))

    def _trial_outcome(self, t):
        """A failed trial is the last error; a later good one clears what came before it."""
        if t.get("status", "ok") != "ok":
            self._set_error(t.get("failure") or "failed", t.get("failure_cause") or "trial", t["index"])
        elif self._error is not None and self._error["source"] != "run":
            self._error = None

    def annotate_trial(self, index: int, **fields) -> None:
        """Add what the run directory knows (image, ratings, failure) to a trial."""
        with self._lock:
            if index not in self._by_index:
                return
            self._trials[self._by_index[index]].update(fields)
        self._changed("trial")

    def set_actuator(self, target, measured, moving: bool, last_error: str) -> None:
        with self._lock:
            self._actuator = {"target": list(target), "measured": list(measured), "moving": bool(moving),
                              "last_error": last_error}
            if last_error and last_error != self._robot_error:
                self._set_error(last_error, "robot")
            self._robot_error = last_error
        self._changed("actuator")

    def set_scores(self, scores: Dict[str, float], face_found: bool) -> None:
        with self._lock:
            self._scores = {"scores": {e: float(scores[e]) for e in EMOTIONS if e in scores},
                            "face_found": bool(face_found), "time": self._clock()}
        self._changed("scores")

    def _deadline(self, snapshot):
        """When an open window (a rating's or a comparison's) closes: None without a timeout."""
        timeout = snapshot.get("timeout_s") if snapshot.get("awaiting") else None
        return None if not timeout else self._clock() + float(timeout) - float(snapshot.get("waiting_s") or 0.0)

    def _follow_asking(self, snapshot, page):
        """A run this console did not see start that awaits people is followed from now on."""
        if snapshot.get("awaiting") and self._run["status"] not in ACTIVE:
            self._start(snapshot.get("emotion"), None, "observed", "running")
        if snapshot.get("awaiting") or snapshot.get("last_trial") is not None:
            self._rater_page = page

    def set_ratings(self, snapshot: dict) -> None:
        """What borfeo/rating_request says (web_ratings.snapshot_from_msg)."""
        with self._lock:
            self._follow_asking(snapshot, "/rate")
            self._ratings = dict(snapshot)
            self._rating_deadline = self._deadline(snapshot)
        self._changed("ratings")

    def set_comparison(self, snapshot: dict) -> None:
        """What borfeo/comparison_request says (web_comparisons_msg.snapshot_from_msg): awaiting,
        trial, other, emotion, trial_image and other_image (relative to the run directory),
        min_raters, raters, waiting_s, timeout_s, last_trial, last_outcome."""
        with self._lock:
            self._follow_asking(snapshot, "/compare")
            self._comparison = dict(snapshot)
            self._comparison_deadline = self._deadline(snapshot)
        self._changed("comparison")

    def set_error(self, message: str, source: str) -> None:
        with self._lock:
            self._set_error(message, source)
        self._changed("error")

    def set_links(self, links: dict) -> None:
        """The URLs to show: `console`, `rate` (the rater's page, with the token if one is
        needed) and `reachable` (False: bound to loopback, a tablet cannot open them)."""
        with self._lock:
            self._links = dict(links)
        self._changed("links")

    def set_camera(self, jpeg: bytes, stamp: float) -> None:
        now = self._clock()
        with self._lock:
            self._camera_times = [t for t in self._camera_times if now - t < 5.0] + [now]
            span = self._camera_times[-1] - self._camera_times[0]
            rate = (len(self._camera_times) - 1) / span if span > 0 else None
            self._camera = {"seq": self._camera["seq"] + 1, "stamp": stamp, "jpeg": jpeg, "rate_hz": rate}
        self._changed("camera")

    # -- reads (from the server's loop) --------------------------------------------------------
    def camera(self):
        """(seq, jpeg bytes or None) of the newest frame."""
        with self._lock:
            return self._camera["seq"], self._camera["jpeg"]

    def trial(self, index: int) -> Optional[dict]:
        with self._lock:
            place = self._by_index.get(index)
            return None if place is None else dict(self._trials[place])

    def generation(self) -> int:
        """+1 per run: `live()["generation"]`, without building the rest."""
        with self._lock:
            return self._generation

    def image_of(self, index: int):
        """Trial `index`'s saved frame (relative to the run directory): the trial's own, or for
        a trial that awaits comparison (not written yet) the one the raters are shown; None
        when it has none (yet); False when this run has no trial `index`."""
        with self._lock:
            c = self._comparison
            shown = {c.get("trial"): c.get("trial_image"), c.get("other"): c.get("other_image")} \
                if c.get("awaiting") else {}
            place = self._by_index.get(index)
            if place is None:
                return shown.get(index) or (None if index in shown else False)
            return self._trials[place].get("image") or shown.get(index)

    def run_dir(self) -> Optional[str]:
        with self._lock:
            return self._run["run_dir"]

    def report_path(self) -> Optional[str]:
        """The run's report (its index.html on disk), once written."""
        with self._lock:
            return self._run["report"]

    def trials_since(self, count: int) -> List[dict]:
        with self._lock:
            return [dict(t) for t in self._trials[count:]]

    def trial_count(self) -> int:
        with self._lock:
            return len(self._trials)

    def live(self) -> dict:
        """Everything but the trial list: small, sent whenever something changes."""
        with self._lock:
            return self._live()

    def snapshot(self) -> dict:
        with self._lock:
            state = self._live()
            state["trials"] = [dict(t) for t in self._trials]
        return state

    @staticmethod
    def _window(asking, deadline, now):
        """How many more raters an open window needs, and its seconds left (None: no timeout)."""
        return {"needed": max(0, int(asking.get("min_raters") or 0) - len(asking.get("raters") or [])),
                "remaining_s": None if deadline is None else round(max(0.0, deadline - now), 1)}

    def _live(self):
        now = self._clock()
        run = dict(self._run)
        started, ended = run["started"], run["ended"]
        run["elapsed_s"] = None if started is None else round((ended or now) - started, 1)
        done = len(self._trials)
        run["trials_done"] = done
        run["eta_s"] = None
        run["report"] = "/report/" if run["report"] else None
        if run["status"] == "running" and run["n_trials"] and len(self._arrivals) >= 2:
            per_trial = (self._arrivals[-1] - self._arrivals[0]) / (len(self._arrivals) - 1)
            run["eta_s"] = round(max(0, run["n_trials"] - done) * per_trial, 1)
            run["seconds_per_trial"] = round(per_trial, 2)
        last = self._trials[-1] if self._trials else None
        current = None
        awaiting = bool(self._ratings.get("awaiting"))
        comparing = bool(self._comparison.get("awaiting"))
        if run["status"] in ("running", "cancelling") and (awaiting or comparing or not run["n_trials"]
                                                           or done < run["n_trials"]):
            index = self._ratings["trial"] if awaiting else self._comparison["trial"] if comparing else done
            current = {"index": index, "awaiting_ratings": awaiting,
                       "phase": "rating" if awaiting else "comparing" if comparing else "measuring"}
        run["rater_page"] = self._rater_page
        ratings = dict(self._ratings)
        if awaiting:
            ratings.update(self._window(ratings, self._rating_deadline, now))
        comparison = None
        if comparing:
            c = self._comparison
            comparison = {"trial": c["trial"], "other": c["other"],
                          "images": ["/api/trials/%d/image" % c["trial"], "/api/trials/%d/image" % c["other"]],
                          "emotion": c.get("emotion"), "min_raters": int(c.get("min_raters") or 0),
                          "raters": list(c.get("raters") or [])}
            comparison.update(self._window(comparison, self._comparison_deadline, now))
        best = self._best
        return {
            "server_time": now, "generation": self._generation, "run": run, "current_trial": current,
            "last_trial": dict(last) if last else None,
            "best": [{"index": t["index"], "objective": t["objective"], "phase": t.get("phase"),
                      "values": t.get("values"), "image": "/api/trials/%d/image" % t["index"]
                      if t.get("image") else None} for t in best],
            "actuator": self._actuator, "scores": self._scores, "ratings": ratings, "comparison": comparison,
            "comparison_last": None if self._comparison.get("last_trial") is None else {
                "trial": self._comparison["last_trial"], "outcome": self._comparison.get("last_outcome")},
            "last_error": dict(self._error, age_s=round(now - self._error["time"], 1)) if self._error else None,
            "links": dict(self._links),
            "camera": {"seq": self._camera["seq"], "stamp": self._camera["stamp"],
                       "rate_hz": self._camera["rate_hz"]},
            "emotions": list(EMOTIONS),
        }
