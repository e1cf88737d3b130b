"""`rosrun borfeo expressions` with the running graph's runs root: the ROS half of
borfeo_ros.robot.library_cli, which stays ROS-free.

Without --runs-root the command asks the ROS master for /borfeo/runs_root (what
optimize.launch and sim.launch set), with a short timeout, so the list is the
one the running graph writes to, not ~/borfeo_runs."""

import socket
import xmlrpc.client

from borfeo_ros.robot import library_cli

RUNS_ROOT_PARAM = "/borfeo/runs_root"
MASTER_TIMEOUT = 1.0    # s: a command line should not hang on a master that does not answer


def graph_runs_root(timeout=MASTER_TIMEOUT):
    """(the master's /borfeo/runs_root, or None; a sentence saying where it came from, or why there is none)."""
    try:
        import rosgraph
    except ImportError:
        return None, "ROS (rosgraph) is not installed here"
    try:
        uri = rosgraph.get_master_uri()
    except ValueError as e:
        return None, "ROS_MASTER_URI is not usable: %s" % e
    previous = socket.getdefaulttimeout()
    socket.setdefaulttimeout(timeout)       # rosgraph's XML-RPC proxy has no timeout of its own
    try:
        master = rosgraph.Master("/borfeo_expressions")
        if not master.hasParam(RUNS_ROOT_PARAM):
            return None, "the ROS master at %s has no %s" % (uri, RUNS_ROOT_PARAM)
        return str(master.getParam(RUNS_ROOT_PARAM)), "the ROS param %s of the master at %s" % (RUNS_ROOT_PARAM, uri)
    except (OSError, xmlrpc.client.Error, rosgraph.MasterException):
        return None, "no ROS master answered at %s within %g s" % (uri, timeout)
    finally:
        socket.setdefaulttimeout(previous)


def main(argv=None):
    return library_cli.main(argv, graph_runs_root=graph_runs_root)
