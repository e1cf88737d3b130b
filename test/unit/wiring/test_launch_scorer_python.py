"""backend:=pyfeat runs scorer_node with the py-feat venv's interpreter.

The launch files are loaded by roslaunch's own XML loader (no roscore), and
tools/pyfeat_python.sh, the launch-prefix, is run for real: it hands its
arguments to the venv's python3, or says what to run when there is no venv.
"""

import os
import subprocess
import sys

import pytest
from roslaunch.config import ROSLaunchConfig
from roslaunch.xmlloader import XmlLoader

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
WRAPPER = os.path.join(REPO, "tools", "pyfeat_python.sh")


def scorer_prefix(monkeypatch, launch, *args):
    monkeypatch.setenv("ROS_PACKAGE_PATH", REPO)  # $(find borfeo): found by its package.xml
    config = ROSLaunchConfig()
    XmlLoader().load(os.path.join(REPO, "launch", launch), config, argv=["roslaunch"] + list(args),
                     verbose=False)
    (node,) = [n for n in config.nodes if n.type == "scorer_node"]
    return node.launch_prefix or ""


@pytest.mark.parametrize("launch", ["scorer.launch", "optimize.launch"])
def test_pyfeat_runs_in_the_pyfeat_venv_and_minixception_in_the_workspace(monkeypatch, launch):
    assert scorer_prefix(monkeypatch, launch) == ""
    assert scorer_prefix(monkeypatch, launch, "backend:=minixception") == ""
    shell, script = scorer_prefix(monkeypatch, launch, "backend:=pyfeat").split(" ")
    assert shell == "bash" and os.path.realpath(script) == os.path.realpath(WRAPPER)


@pytest.mark.parametrize("launch", ["scorer.launch", "optimize.launch"])
def test_the_python_argument_overrides_the_choice(monkeypatch, launch):
    assert scorer_prefix(monkeypatch, launch, "backend:=pyfeat", "python:=none") == ""
    assert scorer_prefix(monkeypatch, launch, "backend:=pyfeat", "python:=/opt/v/bin/python") == "/opt/v/bin/python"
    assert scorer_prefix(monkeypatch, launch, "python:=/opt/v/bin/python") == "/opt/v/bin/python"


def run_wrapper(venv, *args):
    env = dict(os.environ, BORFEO_PYFEAT_VENV=str(venv))
    return subprocess.run(["bash", WRAPPER] + list(args), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                          universal_newlines=True, env=env, timeout=30)


def test_a_missing_pyfeat_venv_says_what_to_run(tmp_path):
    done = run_wrapper(tmp_path / "absent", "-c", "print('ran')")
    assert done.returncode == 2 and done.stdout == ""
    assert "there is no py-feat venv at %s" % (tmp_path / "absent") in done.stderr
    assert "bash %s/tools/setup_pyfeat.sh" % os.path.realpath(REPO) in done.stderr
    assert "backend:=minixception" in done.stderr


def make_venv(path, finished):
    (path / "bin").mkdir(parents=True)
    os.symlink(sys.executable, str(path / "bin" / "python3"))
    if finished:
        (path / ".borfeo-pyfeat-requirements").write_text("stamp\n")
    return path


def test_an_unfinished_pyfeat_venv_is_not_used(tmp_path):
    done = run_wrapper(make_venv(tmp_path / "v", finished=False), "-c", "print('ran')")
    assert done.returncode == 2 and "ran" not in done.stdout
    assert "unfinished" in done.stderr and "tools/setup_pyfeat.sh" in done.stderr


def test_a_finished_pyfeat_venv_runs_the_node_with_its_arguments(tmp_path):
    done = run_wrapper(make_venv(tmp_path / "v", finished=True), "-c",
                       "import sys; print(sys.argv[1:])", "__name:=scorer_node", "x y")
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "['__name:=scorer_node', 'x y']"
