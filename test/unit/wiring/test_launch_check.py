"""The pre-launch check (scripts/launch_check): what it refuses, how it finds the nodes
that already run, and that each launch file names exactly the nodes it starts.
The real launch against a running run is rostest launch_guard.test."""

import os
import socket
import subprocess
import sys
import threading
import time
from xmlrpc.server import SimpleXMLRPCServer

import pytest
from roslaunch.config import load_config_default

from borfeo_ros.files import folder_problem
from borfeo_ros.scoring.backends import backend_problem
from borfeo_ros.scoring.frame_source import source_problem
from borfeo_wiring import launch_check
from borfeo_wiring.launch_check import (
    RunningNode,
    conflict_message,
    launch_namespace,
    launching_argv,
    node_conflicts,
    port_problem,
    roslaunch_argv,
    running_nodes,
)

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
SCRIPT = os.path.join(REPO, "scripts", "launch_check")


# ---- what a launch needs -------------------------------------------------------------

def test_a_runs_root_under_a_file_or_that_is_a_file_is_refused_and_nothing_is_made(tmp_path):
    (tmp_path / "notes.txt").write_text("x")
    assert folder_problem(str(tmp_path)) == ""
    assert folder_problem(str(tmp_path / "new" / "runs")) == "" and not (tmp_path / "new").exists()
    assert folder_problem(str(tmp_path / "notes.txt")) == "%s is a file, not a folder" % (tmp_path / "notes.txt")
    assert folder_problem(str(tmp_path / "notes.txt" / "runs")) == (
        "%s is a file, so no folder can be made under it" % (tmp_path / "notes.txt"))
    os.symlink(str(tmp_path / "gone"), str(tmp_path / "link"))
    assert folder_problem(str(tmp_path / "link" / "runs")) == "%s is a broken link" % (tmp_path / "link")


def test_a_busy_web_port_is_refused_and_a_free_one_passes():
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(1)
    port = server.getsockname()[1]
    try:
        problem = port_problem("127.0.0.1", port)
        assert problem.startswith("web_port %d on 127.0.0.1 cannot be bound" % port)
        assert "web_port:=%d" % (port + 1) in problem
    finally:
        server.close()
    assert port_problem("127.0.0.1", port) == ""
    assert port_problem("127.0.0.1", 0) == ""          # any free port


def test_a_missing_camera_source_is_refused(tmp_path):
    assert source_problem("97") == "there is no camera device /dev/video97"
    assert source_problem("/dev/video97") == "there is no camera device /dev/video97"
    assert "holds no images" in source_problem(str(tmp_path))
    (tmp_path / "f.png").write_bytes(b"")
    assert source_problem(str(tmp_path)) == ""
    assert source_problem(str(tmp_path / "clip.mp4")) == "there is no video file %s" % (tmp_path / "clip.mp4")


def test_a_scorer_without_its_model_or_packages_is_refused():
    assert backend_problem("minixception") == ""
    assert backend_problem("resmasknet").startswith("unknown scoring backend 'resmasknet'; available:")
    pytest.importorskip("numpy")
    try:
        import feat  # noqa: F401
        pytest.skip("py-feat is installed in this interpreter")
    except ImportError:
        assert "py-feat" in backend_problem("pyfeat")


def test_the_scorer_is_asked_in_its_own_interpreter(tmp_path):
    said = tmp_path / "python"
    said.write_text("#!/bin/sh\necho 'borfeo: refused: backend pyfeat: packages missing: timm' >&2\nexit 2\n")
    said.chmod(0o755)
    assert launch_check.scorer_problem("pyfeat", str(said)) == (
        "backend pyfeat, run by %s: backend pyfeat: packages missing: timm" % said)
    assert launch_check.scorer_problem("minixception", sys.executable) == ""


# ---- who launched us, and where ------------------------------------------------------

@pytest.fixture
def fake_roslaunch(tmp_path):
    """Start a process whose program is called roslaunch; yields start(args) -> pid."""
    program = tmp_path / "roslaunch"
    program.write_text("import time\ntime.sleep(30)\n")
    procs = []

    def start(*args):
        procs.append(subprocess.Popen([sys.executable, str(program)] + list(args)))
        time.sleep(0.2)
        return procs[-1].pid
    yield start
    for p in procs:
        p.kill()
        p.wait()


def test_only_a_roslaunch_that_starts_its_file_is_checked(fake_roslaunch):
    assert roslaunch_argv(os.getpid()) is None
    launching = fake_roslaunch("borfeo", "optimize.launch", "emotion:=fear")
    assert roslaunch_argv(launching) == ["borfeo", "optimize.launch", "emotion:=fear"]
    assert launching_argv(launching) == ["borfeo", "optimize.launch", "emotion:=fear"]
    assert launching_argv(fake_roslaunch("--nodes", "borfeo", "optimize.launch")) is None
    assert launching_argv(fake_roslaunch("--dump-params", "borfeo", "optimize.launch")) is None


def test_read_by_a_test_or_roslaunch_check_the_file_is_not_checked():
    proc = subprocess.run([sys.executable, SCRIPT, "--from-launch", "--nodes", "robot_bridge",
                           "--runs-root", "/proc/version/runs"], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    assert proc.returncode == 0 and proc.stderr == b""
    assert proc.stdout.decode() == "not checked (this file is read, not launched): robot_bridge"


@pytest.mark.parametrize("env, argv, ns, expect", [
    ({}, [], "none", "/"),
    ({"ROS_NAMESPACE": "face2"}, [], "none", "/face2/"),
    ({"ROS_NAMESPACE": "face2"}, ["borfeo", "optimize.launch", "__ns:=face3"], "none", "/face3/"),
    ({}, [], "face2", "/face2/"),                           # a parent's <group ns="face2">
    ({"ROS_NAMESPACE": "lab"}, [], "face2", "/lab/face2/"),
    ({"ROS_NAMESPACE": "lab"}, [], "/face2", "/face2/"),
])
def test_the_namespace_is_roslaunchs_then_the_parents(env, argv, ns, expect):
    assert launch_namespace(ns, argv, env) == expect


# ---- nodes that already run ----------------------------------------------------------

def test_a_registered_node_counts_only_while_it_answers():
    uris = {"/robot_bridge": "http://a:1/", "/optimizer_node": "http://a:2/"}
    pids = {"http://a:1/": 101}                      # the optimizer was killed: its registration stayed
    found = running_nodes(["/sim_nikola", "/robot_bridge", "/optimizer_node"], uris.get, pids.get)
    assert found == [RunningNode("/robot_bridge", 101)]


def test_the_refusal_names_what_runs_and_how_to_stop_it():
    text = conflict_message([RunningNode("/optimizer_node", 1, "a surprise run of 12 trials"),
                             RunningNode("/robot_bridge", 2, "the face held by /optimizer_node (surprise run)")],
                            "http://localhost:11311", "/")
    assert text.startswith("borfeo already runs in namespace / of the master at http://localhost:11311: "
                           "/optimizer_node (a surprise run of 12 trials), /robot_bridge (the face held by "
                           "/optimizer_node (surprise run))")
    assert "rosnode kill /optimizer_node /robot_bridge" in text and "ROS_NAMESPACE=face2 roslaunch" in text
    assert "\n" not in text


class FakeGraph:
    """A master and the nodes it knows, over XML-RPC: lookupNode, getParam, and each node's getPid."""

    def __init__(self, nodes, params):
        self.servers = []
        self.master = self._serve({
            "getPid": lambda caller: [1, "", 1],
            "lookupNode": lambda caller, name: [1, "", nodes[name]] if name in nodes else [-1, "unknown node", ""],
            "getParam": lambda caller, key: [1, "", params[key]] if key in params else [-1, "no param", 0],
        })

    def _serve(self, functions):
        server = SimpleXMLRPCServer(("127.0.0.1", 0), logRequests=False, allow_none=True)
        for name, f in functions.items():
            server.register_function(f, name)
        threading.Thread(target=server.serve_forever, daemon=True).start()
        self.servers.append(server)
        return "http://127.0.0.1:%d/" % server.server_address[1]

    def node(self, pid):
        return self._serve({"getPid": lambda caller: [1, "", pid]})

    def close(self):
        for s in self.servers:
            s.shutdown()
            s.server_close()


def test_the_check_asks_the_master_and_each_node(monkeypatch):
    nodes, params = {}, {"/optimizer_node/emotion": "surprise", "/optimizer_node/n_trials": 12}
    graph = FakeGraph(nodes, params)
    try:
        nodes["/optimizer_node"] = graph.node(4242)
        nodes["/sim_nikola"] = "http://127.0.0.1:1/"          # registered, gone
        monkeypatch.setenv("ROS_MASTER_URI", graph.master)
        monkeypatch.setattr(launch_check, "face_holder", lambda ns: "/optimizer_node (surprise run)")
        problems, notes = node_conflicts(["sim_nikola", "optimizer_node"], "/")
        assert len(problems) == 1 and notes == []
        assert "/optimizer_node (a surprise run of 12 trials)" in problems[0] and "/sim_nikola" not in problems[0]
        problems, notes = node_conflicts(["sim_nikola", "optimizer_node"], "/face2/")
        assert problems == [] and notes == ["none of /face2/sim_nikola, /face2/optimizer_node runs on %s"
                                            % graph.master]
    finally:
        graph.close()
    monkeypatch.setenv("ROS_MASTER_URI", "http://127.0.0.1:1/")
    assert node_conflicts(["robot_bridge"], "/") == ([], ["no master at http://127.0.0.1:1/ yet: nothing of borfeo "
                                                          "runs there"])


def test_each_problem_is_one_line_and_the_status_is_2(tmp_path):
    (tmp_path / "file").write_text("")
    env = dict(os.environ, ROS_MASTER_URI="http://127.0.0.1:1/")
    proc = subprocess.run([sys.executable, SCRIPT, "--nodes", "robot_bridge", "--runs-root", str(tmp_path / "file/r"),
                           "--camera", "97", "--robot-file", str(tmp_path / "file")],
                          stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env)
    lines = proc.stderr.decode().splitlines()
    assert proc.returncode == 2 and proc.stdout == b""
    assert lines[0] == "borfeo: refused: runs_root %s: %s is a file, so no folder can be made under it" % (
        tmp_path / "file/r", tmp_path / "file")
    assert lines[1].startswith("borfeo: refused: robot_file: ") and lines[2] == (
        "borfeo: refused: camera_device 97: there is no camera device /dev/video97")
    assert len(lines) == 3


# ---- each launch file names the nodes it starts --------------------------------------

@pytest.fixture
def borfeo_on_the_package_path(monkeypatch):
    monkeypatch.setenv("ROS_PACKAGE_PATH", REPO)


@pytest.mark.parametrize("name, args", [
    ("optimize.launch", ()),
    ("optimize.launch", ("sim:=false", "record:=true", "web:=true", "diagnostics:=false")),
    ("optimize.launch", ("record:=true",)),
    ("sim.launch", ()),
    ("sim.launch", ("diagnostics:=false",)),
    ("robot.launch", ()),
    ("bridge.launch", ()),
    ("bridge.launch", ("diagnostics:=false",)),
    ("scorer.launch", ()),
])
def test_the_check_names_every_node_the_launch_starts(borfeo_on_the_package_path, name, args):
    config = load_config_default([(os.path.join(REPO, "launch", name), list(args))], None)
    started = sorted(n.name for n in config.nodes)
    checks = [p.value for key, p in config.params.items() if key.endswith("_check")]
    named = sorted(n for text in checks for n in text.split(": ", 1)[1].split(",") if n)
    assert named == started


def test_a_launch_with_check_false_reads_no_check(borfeo_on_the_package_path):
    config = load_config_default([(os.path.join(REPO, "launch", "optimize.launch"), ["check:=false"])], None)
    assert not [key for key in config.params if key.endswith("_check")]
