"""record:=true: where the bag is staged, how the run directory is found, how the bag is placed."""

import datetime
import os
import time

from borfeo_ros.run.bag import BAG_NAME, END_FILE, RunWatch, place_bag, staging_path
from borfeo_ros.run.trial_log import RUN

NOW = datetime.datetime(2026, 12, 15, 10, 15, 0)


def make_run(root, name, age=0.0, ended=False):
    run = os.path.join(str(root), name)
    os.makedirs(run)
    for f in [RUN] + ([END_FILE] if ended else []):
        path = os.path.join(run, f)
        with open(path, "w") as out:
            out.write("x\n")
        if age:
            t = time.time() - age
            os.utime(path, (t, t))
    return run


def test_staging_paths_are_new_files_under_bags(tmp_path):
    first = staging_path(str(tmp_path), "sadness", NOW)
    assert first == os.path.join(str(tmp_path), "bags", "sadness_20261215-101500.bag")
    assert os.path.isdir(os.path.join(str(tmp_path), "bags"))
    open(first + ".active", "w").close()  # rosbag is writing it
    assert staging_path(str(tmp_path), "sadness", NOW).endswith("sadness_20261215-101500_2.bag")
    assert staging_path(str(tmp_path), "", NOW).endswith("server_20261215-101500.bag")


def test_only_a_run_started_while_recording_is_the_run(tmp_path):
    make_run(tmp_path, "fear_old", age=3600, ended=True)
    since = time.time() - 1
    watch = RunWatch(str(tmp_path), since)
    assert watch.started() == [] and watch.run_dir() is None
    run = make_run(tmp_path, "fear_new")
    assert watch.run_dir() == run and not watch.ended(run)
    with open(os.path.join(run, END_FILE), "w") as f:
        f.write("done\n")
    assert watch.ended(run)


def test_two_runs_in_one_recording_have_no_single_run_dir(tmp_path):
    watch = RunWatch(str(tmp_path), time.time() - 1)
    make_run(tmp_path, "a")
    make_run(tmp_path, "b")
    assert len(watch.started()) == 2 and watch.run_dir() is None


def test_a_resumed_run_is_known_and_its_old_summary_is_not_an_end(tmp_path):
    run = make_run(tmp_path, "sadness_1", age=3600, ended=True)
    watch = RunWatch(str(tmp_path), time.time() - 1, resume_dir=run)
    assert watch.run_dir() == run
    assert not watch.ended(run)  # the summary of the earlier session
    os.utime(os.path.join(run, END_FILE))
    assert watch.ended(run)


def test_a_folder_without_run_yaml_is_not_a_run(tmp_path):
    watch = RunWatch(str(tmp_path), time.time() - 1)
    os.makedirs(os.path.join(str(tmp_path), "bags"))
    assert watch.started() == []
    assert RunWatch(str(tmp_path / "absent"), 0).started() == []


def test_the_bag_is_moved_into_the_run_directory(tmp_path):
    run = make_run(tmp_path, "r")
    bag = staging_path(str(tmp_path), "r", NOW)
    with open(bag, "wb") as f:
        f.write(b"#ROSBAG V2.0\n")
    placed = place_bag(bag, run)
    assert placed == os.path.join(run, BAG_NAME) and not os.path.exists(bag)
    with open(placed, "rb") as f:
        assert f.read() == b"#ROSBAG V2.0\n"
    second = staging_path(str(tmp_path), "r", NOW)
    open(second, "w").close()
    assert place_bag(second, run) == os.path.join(run, "run_2.bag")  # a resumed run keeps both


def test_an_unclosed_bag_is_moved_as_active_and_a_missing_one_is_told(tmp_path):
    run = make_run(tmp_path, "r")
    bag = staging_path(str(tmp_path), "r", NOW)
    open(bag + ".active", "w").close()
    assert place_bag(bag, run) == os.path.join(run, BAG_NAME + ".active")
    assert place_bag(os.path.join(str(tmp_path), "bags", "none.bag"), run) is None
