"""Reading run folders for studies: a babble run (no target emotion) is left out of a folder
of runs, and refused by name when it is named itself."""
import json
import os

import pytest

from borfeo_ros.analysis.run_folders import RunFolderError, discover_runs, is_babble_run, load_run


def write_run(root, name, meta):
    d = os.path.join(str(root), name)
    os.makedirs(d)
    with open(os.path.join(d, "run.yaml"), "w") as f:
        json.dump(meta, f)                     # JSON is YAML
    with open(os.path.join(d, "trials.jsonl"), "w") as f:
        f.write("")
    return d


def test_a_folder_of_runs_gives_its_emotion_runs_and_a_named_babble_run_is_refused(tmp_path):
    sad = write_run(tmp_path, "sadness_20261220-100000", {"emotion": "sadness"})
    babble = write_run(tmp_path, "babble_20261220-090000", {"mode": "babble"})
    assert is_babble_run(babble) and not is_babble_run(sad)
    assert discover_runs([str(tmp_path)], emotion_runs=True) == [sad]
    assert discover_runs([str(tmp_path)]) == [babble, sad]          # the report reads both
    assert load_run(sad).emotion == "sadness"
    with pytest.raises(RunFolderError, match="a babble run .mode: babble. has no target emotion"):
        load_run(discover_runs([babble], emotion_runs=True)[0])
