"""The console's trials from their messages and the run directory (borfeo_web.rundir, .state):
two overlapping runs of one emotion are never mixed, each trial appends and reads only its
own record, the image comes from the message, a console started mid-run reads the log once."""

import os

from borfeo_ros.run.trial_record import append_trial
from borfeo_web.rundir import TrialFeed, TrialsTail
from borfeo_web.state import ConsoleState
from test_web_api import call, console, trial  # noqa: F401  (console: a fixture)


def run_dir(tmp_path, name):
    path = tmp_path / name
    os.makedirs(str(path / "images"))
    return str(path)


def record(index, objective, rater="R1", status="ok"):
    """A trials.jsonl line with what only the record has (the ratings, people's choices)."""
    return {"index": index, "emotion": "sadness", "phase": "initial", "objective": objective,
            "status": status, "scores": {"sadness": objective or 0.0}, "values": [128] * 3,
            "image": "images/trial_%04d.png" % index, "ratings": [{"rater": rater, "ratings": {"sadness": 4}}],
            "partner": index - 1, "comparisons": [{"trial": index, "other": index - 1, "rater": rater,
                                                   "choice": "tie"}]}


def message(index, objective, directory):
    """A trial as web_node makes it of a Trial message (run_dir and image from the message)."""
    return dict(trial(index, objective), run_dir=directory, image="images/trial_%04d.png" % index)


def write_and_send(feed, directory, index, objective, rater="R1"):
    """What the optimizer does: the record, fsynced, then the message."""
    append_trial(os.path.join(directory, "trials.jsonl"), record(index, objective, rater))
    return feed.trial(message(index, objective, directory))


def test_two_overlapping_runs_of_one_emotion_are_not_mixed(tmp_path):
    # Two runs of sadness started within a second: the old mtime guess could not tell them apart.
    a, b = run_dir(tmp_path, "sadness_20261220-100000"), run_dir(tmp_path, "sadness_20261220-100001")
    state = ConsoleState()
    feed = TrialFeed(state)
    state.run_update("starting", emotion="sadness", n_trials=4, source="goal")
    state.run_update("running", run_dir=a)
    feed.follow(a)
    for i in range(3):
        assert write_and_send(feed, a, i, [0.1, 0.2, 0.3][i], rater="A")
        assert not write_and_send(feed, b, i, 0.9, rater="B")     # the other run's same index
    snap = state.snapshot()
    assert [t["index"] for t in snap["trials"]] == [0, 1, 2]
    assert [t["objective"] for t in snap["trials"]] == [0.1, 0.2, 0.3]
    assert {r["rater"] for t in snap["trials"] for r in t["ratings"]} == {"A"}
    assert snap["run"]["run_dir"] == a and snap["best"][0]["objective"] == 0.3
    # Run a ends; b's next trial is followed from then on, with b's trials before it (its log,
    # read once) and none of a's.
    state.run_update("done", message="3 trials")
    assert write_and_send(feed, b, 3, 0.95, rater="B")
    snap = state.snapshot()
    assert snap["run"]["run_dir"] == b and snap["run"]["source"] == "observed"
    assert [t["index"] for t in snap["trials"]] == [0, 1, 2, 3]
    assert [t["objective"] for t in snap["trials"]] == [0.9, 0.9, 0.9, 0.95]
    assert {r["rater"] for t in snap["trials"] for r in t["ratings"]} == {"B"}
    assert not write_and_send(feed, a, 3, 0.4, rater="A")      # a late trial of a stays out


def test_run_state_naming_another_run_directory_is_a_new_run(tmp_path):
    a, b = run_dir(tmp_path, "sadness_1"), run_dir(tmp_path, "sadness_2")
    state = ConsoleState()
    feed = TrialFeed(state)
    state.run_update("running", emotion="sadness", n_trials=5, run_dir=a)
    assert write_and_send(feed, a, 0, 0.5)
    first = state.generation()
    state.run_update("running", run_dir=b)
    assert state.generation() == first + 1 and state.run_dir() == b and state.trial_count() == 0
    assert not feed.trial(message(1, 0.5, a))


def test_each_trial_is_appended_and_reads_only_the_lines_written_since(tmp_path, monkeypatch):
    d = run_dir(tmp_path, "sadness_1")
    state = ConsoleState()
    feed = TrialFeed(state)
    state.run_update("running", emotion="sadness", n_trials=50, run_dir=d)
    read = []
    real = TrialsTail.read_new

    def counting(self):
        records = real(self)
        read.append(len(records))
        return records
    monkeypatch.setattr(TrialsTail, "read_new", counting)
    changes = []
    state.on_change = changes.append
    for i in range(40):
        assert write_and_send(feed, d, i, 0.01 * i)
    assert read == [1] * 40                     # each trial read its own line, and only it
    assert state.trial_count() == 40 and [t["index"] for t in state.trials_since(38)] == [38, 39]
    assert state.trial(7)["ratings"] == [{"rater": "R1", "ratings": {"sadness": 4}}]
    assert (state.trial(7)["partner"], state.trial(7)["comparisons"]) == (
        6, [{"trial": 7, "other": 6, "rater": "R1", "choice": "tie"}])
    assert [b["index"] for b in state.live()["best"]] == [39, 38, 37]
    assert "trial" in changes


def test_a_tail_waits_for_a_line_being_written_and_rereads_a_rewritten_file(tmp_path):
    d = run_dir(tmp_path, "sadness_1")
    path = os.path.join(d, "trials.jsonl")
    tail = TrialsTail(d)
    assert tail.read_new() == []                # no file yet
    append_trial(path, record(0, 0.2))
    with open(path, "a") as f:
        f.write('{"index": 1, "objective"')     # half-written
    assert [r["index"] for r in tail.read_new()] == [0]
    with open(path, "a") as f:
        f.write(': 0.3}\n')
    assert [(r["index"], r["objective"]) for r in tail.read_new()] == [(1, 0.3)]
    assert tail.read_new() == []
    with open(path, "w") as f:                  # a resume rewrote it without a torn line
        f.write('{"index": 0, "objective": 0.2}\n')
    assert [r["index"] for r in tail.read_new()] == [0]


def test_a_console_started_mid_run_reads_the_log_once_then_appends(tmp_path):
    d = run_dir(tmp_path, "sadness_1")
    for i in range(3):
        append_trial(os.path.join(d, "trials.jsonl"), record(i, [0.4, 0.2, 0.6][i]))
    state = ConsoleState()
    feed = TrialFeed(state)
    # The latched borfeo/run_state is the first thing a late console hears.
    state.run_update("running", emotion="sadness", n_trials=6, source="goal", run_dir=d)
    feed.follow(d)
    trials = state.snapshot()["trials"]
    assert [t["index"] for t in trials] == [0, 1, 2]
    # The best so far, worked out from the records (the messages that had it were missed).
    assert [(t["best_objective"], t["best_index"]) for t in trials] == [(0.4, 0), (0.4, 0), (0.6, 2)]
    assert write_and_send(feed, d, 3, 0.1)
    assert [t["index"] for t in state.snapshot()["trials"]] == [0, 1, 2, 3]
    assert state.trial(3)["best_objective"] == 0.1      # the message's own word wins
    # The time left counts only trials that came as they happened.
    assert state.live()["run"]["eta_s"] is None


def test_a_console_that_hears_a_trial_first_shows_the_ones_before_it_in_order(tmp_path):
    d = run_dir(tmp_path, "sadness_1")
    for i in range(4):
        append_trial(os.path.join(d, "trials.jsonl"), record(i, 0.1 * i))
    state = ConsoleState()
    feed = TrialFeed(state)
    assert feed.trial(dict(message(3, 0.3, d), n_trials=8))
    assert [t["index"] for t in state.snapshot()["trials"]] == [0, 1, 2, 3]
    run = state.live()["run"]
    assert run["source"] == "observed" and run["run_dir"] == d and run["n_trials"] == 8
    assert "n_trials" not in state.trial(3)


def test_the_best_three_follow_a_trial_that_gets_worse():
    state = ConsoleState()
    state.run_update("running", emotion="sadness", n_trials=9)
    for i, objective in enumerate([0.5, 0.9, 0.1, 0.7, 0.3]):
        state.add_trial(trial(i, objective))
    assert [b["index"] for b in state.live()["best"]] == [1, 3, 0]
    state.add_trial(dict(trial(1, None), status="failed"))    # its record says it failed after all
    assert [b["index"] for b in state.live()["best"]] == [3, 0, 4]


def test_the_image_url_comes_from_the_message_without_a_record(console, tmp_path):  # noqa: F811
    server, state, _, _ = console
    d = run_dir(tmp_path, "sadness_1")
    with open(os.path.join(d, "images", "trial_0000.png"), "wb") as f:
        f.write(b"\x89PNG fake")
    feed = TrialFeed(state)
    assert feed.trial(message(0, 0.5, d))        # no trials.jsonl: the message is all there is
    status, body = call(server, "/api/state")
    assert body["run"]["run_dir"] == d and body["trials"][0]["image"] == "images/trial_0000.png"
    assert "run_dir" not in body["trials"][0]
    assert body["best"][0]["image"] == "/api/trials/0/image"
    assert call(server, "/api/trials/0/image") == (200, b"\x89PNG fake")
