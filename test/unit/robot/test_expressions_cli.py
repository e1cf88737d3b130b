"""`rosrun borfeo expressions` asks the ROS master for /borfeo/runs_root, briefly: a master that
answers, one without the parameter, none, and one that never answers (no roscore needed: a
stand-in XML-RPC master)."""

import os
import socket
import threading
import time
from xmlrpc.server import SimpleXMLRPCServer

import pytest

from borfeo_wiring.expressions_cli import RUNS_ROOT_PARAM, graph_runs_root


@pytest.fixture
def master(monkeypatch):
    """A stand-in ROS master holding the params of ``params`` (a dict the test fills); ROS_MASTER_URI points at it."""
    params = {}
    server = SimpleXMLRPCServer(("127.0.0.1", 0), logRequests=False, allow_none=True)
    server.register_function(lambda caller, key: [1, "", key in params], "hasParam")
    server.register_function(lambda caller, key: [1, "", params[key]], "getParam")
    threading.Thread(target=server.serve_forever, daemon=True).start()
    monkeypatch.setenv("ROS_MASTER_URI", "http://127.0.0.1:%d" % server.server_address[1])
    yield params
    server.shutdown()
    server.server_close()


def test_the_graphs_runs_root(master):
    master[RUNS_ROOT_PARAM] = "/data/lab_runs"
    root, why = graph_runs_root()
    assert root == "/data/lab_runs"
    assert why == "the ROS param /borfeo/runs_root of the master at %s" % os.environ["ROS_MASTER_URI"]


def test_a_master_without_the_param(master):
    assert graph_runs_root() == (None, "the ROS master at %s has no /borfeo/runs_root" % os.environ["ROS_MASTER_URI"])


def test_no_master(monkeypatch):
    with socket.socket() as s:         # a port nobody listens on once it is closed
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    monkeypatch.setenv("ROS_MASTER_URI", "http://127.0.0.1:%d" % port)
    root, why = graph_runs_root()
    assert root is None and why == "no ROS master answered at http://127.0.0.1:%d within 1 s" % port


def test_a_master_that_never_answers_costs_only_the_timeout(monkeypatch):
    with socket.socket() as silent:    # accepts the connection (backlog), never replies
        silent.bind(("127.0.0.1", 0))
        silent.listen(1)
        monkeypatch.setenv("ROS_MASTER_URI", "http://127.0.0.1:%d" % silent.getsockname()[1])
        start = time.monotonic()
        root, why = graph_runs_root(timeout=0.3)
        assert root is None and "within 0.3 s" in why
        assert time.monotonic() - start < 2.0
    assert socket.getdefaulttimeout() is None      # the process's default is put back
