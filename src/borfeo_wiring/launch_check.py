"""The pre-launch check: `rosrun borfeo launch_check`, run by roslaunch while it reads
a launch file (`<param command="$(find borfeo)/scripts/launch_check --from-launch ...">`).

roslaunch starts a launch's nodes in parallel, and a node that takes a running node's
name replaces it ("new node registered with same name"): a check node inside the launch
would come too late, and roslaunch's `$(eval)` cannot import Python. A param's command,
though, runs while the file is read, before anything of the launch registers or starts;
when it fails, the launch ends there. So this command refuses (exit status 2, one line
per problem on stderr) when

- nodes of the names this launch starts already run in its namespace (the bridge, the
  optimizer and the run it drives, the simulated face, ...): it says what runs, who holds
  the face and how to stop it; a registration whose node no longer answers is no conflict;
- the runs root cannot be written, the robot file does not load, the camera source is
  missing, the web console's port is taken, or the scorer lacks its weights or packages.

Its one line on stdout becomes the param's value. `--from-launch`: only a real launch is
checked (roslaunch's parent process); the same file read by roslaunch-check, rostest
(before its master exists), `roslaunch --nodes` or a test is not. The namespace is
roslaunch's `__ns:=`, else ROS_NAMESPACE, joined with `--ns` (a parent launch that
includes the file under a group's ns names it there: a command cannot see it).
"""

import argparse
import os
import shlex
import socket
import subprocess
import sys
import xmlrpc.client
from dataclasses import dataclass

REFUSED = 2
TIMEOUT = 1.0          # s for each question to the master or a node: a launch should not hang on a silent one
# roslaunch options that read a file and exit without starting it.
LISTING_OPTIONS = ("--nodes", "--args", "--find-node", "--dump-params", "--files", "--ros-args")


def roslaunch_argv(pid):
    """The arguments after the `roslaunch` program of process `pid`, or None when it is no roslaunch."""
    try:
        with open("/proc/%d/cmdline" % pid, "rb") as f:
            args = [a.decode(errors="replace") for a in f.read().split(b"\0")]
    except OSError:
        return None
    for i, arg in enumerate(args[:3]):      # roslaunch, python3 roslaunch, python3 -m roslaunch
        if os.path.basename(arg) == "roslaunch":
            return [a for a in args[i + 1:] if a]
    return None


def launching_argv(parent=None):
    """roslaunch's arguments when this process (its `parent`) is a roslaunch that will start
    the file it reads (not one that only lists it); else None."""
    argv = roslaunch_argv(os.getppid() if parent is None else parent)
    if argv is None or any(a.split("=")[0] in LISTING_OPTIONS for a in argv):
        return None
    return argv


def launch_namespace(ns_arg="", roslaunch_args=(), env=None):
    """The namespace the launch's nodes run in: roslaunch's __ns:=, else ROS_NAMESPACE, then `ns_arg`."""
    from rosgraph.names import get_ros_namespace, make_global_ns, ns_join
    base = get_ros_namespace(env=os.environ if env is None else env, argv=list(roslaunch_args))
    if ns_arg in ("", "none"):
        return base
    return make_global_ns(ns_join(base, ns_arg))


# ---- nodes that already run ------------------------------------------------------

@dataclass
class RunningNode:
    name: str
    pid: int
    about: str = ""         # what it is doing, when it says


def running_nodes(names, lookup, ping):
    """The nodes among `names` (full names) that are registered and answer: `lookup(name)`
    gives the node's URI or None, `ping(uri)` its pid or None. A registration left by a
    node that died is not running: replacing it harms nothing."""
    found = []
    for name in names:
        uri = lookup(name)
        pid = ping(uri) if uri else None
        if pid is not None:
            found.append(RunningNode(name, pid))
    return found


class Master:
    """The few questions the check asks the ROS master and the nodes, each bounded by TIMEOUT."""

    def __init__(self):
        import rosgraph
        self.rosgraph = rosgraph
        self.uri = rosgraph.get_master_uri()
        self.master = rosgraph.Master("/borfeo_launch_check")

    def answers(self):
        try:
            self.master.getPid()
            return True
        except (OSError, xmlrpc.client.Error, self.rosgraph.MasterException):
            return False

    def lookup(self, name):
        try:
            return self.master.lookupNode(name)
        except (OSError, xmlrpc.client.Error, self.rosgraph.MasterException):
            return None

    @staticmethod
    def ping(uri):
        try:
            code, _, pid = xmlrpc.client.ServerProxy(uri).getPid("/borfeo_launch_check")
            return int(pid) if code == 1 else None
        except (OSError, xmlrpc.client.Error, ValueError):
            return None

    def param(self, name, default=None):
        try:
            return self.master.getParam(name)
        except (OSError, xmlrpc.client.Error, self.rosgraph.MasterException):
            return default


def optimizer_about(master, name):
    """What a running optimizer_node is set to do, from its params."""
    emotion, resume = master.param(name + "/emotion", ""), master.param(name + "/resume", "")
    if resume:
        return "resuming %s" % resume
    if emotion:
        return "a %s run of %s trials" % (emotion, master.param(name + "/n_trials", "?"))
    return "an action server waiting for goals"


def face_holder(namespace, timeout=1.5):
    """Who holds the face, from the bridge's latched borfeo/actuator_state ('' free, None unknown).
    Reading a topic takes a node: an anonymous one, which replaces nothing."""
    previous = socket.getdefaulttimeout()
    socket.setdefaulttimeout(None)          # a subscription's sockets keep their own pace
    try:
        import rospy

        from borfeo.msg import ActuatorState
        rospy.init_node("borfeo_launch_check", anonymous=True, disable_signals=True, disable_rosout=True)
        try:
            return rospy.wait_for_message(namespace + "borfeo/actuator_state", ActuatorState, timeout).owner
        finally:
            rospy.signal_shutdown("checked")
    except Exception:          # noqa: BLE001 - the refusal stands without it
        return None
    finally:
        socket.setdefaulttimeout(previous)


def launched_by(pid, name):
    """The pid of the roslaunch that started node `name` (pid `pid`) on this machine, or None."""
    try:
        with open("/proc/%d/cmdline" % pid, "rb") as f:
            if ("__name:=" + name.rsplit("/", 1)[-1]).encode() not in f.read().split(b"\0"):
                return None       # another machine's pid, or not that node
        with open("/proc/%d/stat" % pid) as f:
            parent = int(f.read().rsplit(")", 1)[1].split()[1])
    except (OSError, ValueError, IndexError):
        return None
    return parent if roslaunch_argv(parent) is not None else None


def conflict_message(running, master_uri, namespace):
    """The one line that says what runs, who holds the face, and how to stop it."""
    what = ", ".join(n.name + (" (%s)" % n.about if n.about else "") for n in running)
    launchers = sorted({p for p in (launched_by(n.pid, n.name) for n in running) if p is not None})
    stop = ("Ctrl-C where it was launched (roslaunch pid %s: kill -INT %s)" % (
        ", ".join(map(str, launchers)), " ".join(map(str, launchers))) if launchers else
        "Ctrl-C where it was launched, or rosnode kill %s" % " ".join(n.name for n in running))
    other = "face2" if namespace == "/" else namespace.strip("/") + "_2"
    return ("borfeo already runs in namespace %s of the master at %s: %s; this launch would start nodes of "
            "the same names, which replace the running ones. Stop it first: %s; or give this launch its own "
            "namespace (ROS_NAMESPACE=%s roslaunch ..., or ns:=%s from a parent launch that includes it in "
            "a group ns)" % (namespace, master_uri, what, stop, other, other))


def node_conflicts(names, namespace):
    """(problems, notes) about the launch's node names in `namespace` on the master."""
    from rosgraph.names import ns_join
    try:
        master = Master()
    except ValueError as e:
        return [], ["ROS_MASTER_URI is not usable (%s): roslaunch will say so" % e]
    socket.setdefaulttimeout(TIMEOUT)       # rosgraph's and the nodes' XML-RPC proxies have none of their own
    if not master.answers():
        return [], ["no master at %s yet: nothing of borfeo runs there" % master.uri]
    full = [ns_join(namespace, n) for n in names]
    running = running_nodes(full, master.lookup, master.ping)
    if not running:
        return [], ["none of %s runs on %s" % (", ".join(full), master.uri)]
    for node in running:
        base = node.name.rsplit("/", 1)[-1]
        if base == "optimizer_node":
            node.about = optimizer_about(master, node.name)
        elif base == "robot_bridge":
            holder = face_holder(namespace)
            node.about = "the face held by %s" % holder if holder else ("the face free" if holder == "" else "")
    return [conflict_message(running, master.uri, namespace)], []


# ---- what else a launch needs ------------------------------------------------------

def port_problem(host, port):
    """'' when a server can bind `host`:`port` (as the web console does: address reuse on),
    else who holds it."""
    if int(port) == 0:
        return ""
    s = socket.socket(socket.AF_INET6 if ":" in host else socket.AF_INET, socket.SOCK_STREAM)
    try:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        s.bind((host, int(port)))
    except OSError as e:
        return "web_port %s on %s cannot be bound (%s): another console or server has it; web_port:=%d, " \
               "or stop that one" % (port, host, e.strerror or e, int(port) + 1)
    finally:
        s.close()
    return ""


def robot_file_problem(path):
    from borfeo_ros.robot.robot_file import RobotFileError, load_robot
    try:
        load_robot(path)
    except (RobotFileError, OSError) as e:
        return "robot_file: %s" % e
    return ""


def scorer_problem(backend, prefix=""):
    """'' when the scorer's interpreter (`prefix`, its launch-prefix; '' this one) finds what
    the backend loads; else the first lines of what it says is missing."""
    if not prefix:
        from borfeo_ros.scoring.backends import backend_problem
        problem = backend_problem(backend)
        return "backend %s: %s" % (backend, problem.splitlines()[0]) if problem else ""
    cmd = shlex.split(prefix) + ["-m", "borfeo_wiring.launch_check", "--scorer", backend]
    try:
        proc = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, timeout=60)
    except (OSError, subprocess.TimeoutExpired) as e:
        return "backend %s: the scorer's interpreter (%s) does not run: %s" % (backend, prefix, e)
    if proc.returncode == 0:
        return ""
    said = proc.stderr.decode(errors="replace").strip()
    return "backend %s, run by %s: %s" % (backend, prefix, said.replace("borfeo: refused: ", "", 1))


def resolved(path):
    from borfeo_wiring.params import resolve
    return resolve(path)


# ---- the command line -------------------------------------------------------------

def build_parser():
    # A launch file passes none for what it does not start (an empty launch arg reads as a required one).
    p = argparse.ArgumentParser(prog="launch_check", description=__doc__.split("\n\n")[0],
                                epilog="none, for any of them: not checked")
    p.add_argument("--from-launch", action="store_true",
                   help="run by roslaunch while it reads a launch file: check only a launch that will start")
    p.add_argument("--nodes", default="none", help="the node names the launch starts, comma separated")
    p.add_argument("--ns", default="", help="the namespace a parent launch includes the file in (none: no more)")
    p.add_argument("--runs-root", help="a folder the launch writes to")
    p.add_argument("--robot-file", help="the launch's robot file (relative: from the borfeo package)")
    p.add_argument("--camera", help="the camera source (a device index or path, a video file, an image folder)")
    p.add_argument("--web", help="HOST:PORT the web console binds")
    p.add_argument("--scorer", help="the scoring backend")
    p.add_argument("--scorer-prefix", default="none", help="the scorer's launch-prefix (its interpreter)")
    return p


def given(value):
    return value not in (None, "", "none")


def node_names(text):
    return [n for n in text.split(",") if n and n != "none"]


def check(args, roslaunch_args=()):
    """(problems, notes): one sentence each."""
    problems, notes = [], []

    def add(problem, note):
        (problems if problem else notes).append(problem or note)

    names = node_names(args.nodes)
    if names:
        found, said = node_conflicts(names, launch_namespace(args.ns, roslaunch_args))
        problems += found
        notes += said
    if args.runs_root is not None:
        from borfeo_ros.files import folder_problem
        root = resolved(args.runs_root)
        problem = folder_problem(root)
        add(problem and "runs_root %s: %s" % (root, problem), "runs root %s writable" % root)
    if args.robot_file:
        add(robot_file_problem(resolved(args.robot_file)), "robot file %s loads" % args.robot_file)
    if given(args.camera):
        from borfeo_ros.scoring.frame_source import source_problem
        problem = source_problem(args.camera)
        add(problem and "camera_device %s: %s" % (args.camera, problem), "camera %s there" % args.camera)
    if given(args.web):
        host, _, port = args.web.rpartition(":")
        add(port_problem(host, port), "web port %s free" % args.web)
    if given(args.scorer):
        prefix = "" if args.scorer_prefix in ("", "none") else args.scorer_prefix
        add(scorer_problem(args.scorer, prefix), "backend %s has its model" % args.scorer)
    return problems, notes


def main(argv=None):
    args = build_parser().parse_args(argv)
    roslaunch_args = ()
    if args.from_launch:
        roslaunch_args = launching_argv()
        if roslaunch_args is None:
            sys.stdout.write("not checked (this file is read, not launched): %s" % ",".join(node_names(args.nodes)))
            return 0
    problems, notes = check(args, roslaunch_args)
    for problem in problems:
        print("borfeo: refused: %s" % problem, file=sys.stderr)
    if problems:
        if args.from_launch:
            print("borfeo: nothing of this launch was started (roslaunch's 'Cannot load command parameter' "
                  "below is this refusal)", file=sys.stderr)
        return REFUSED
    sys.stdout.write("; ".join(notes))
    return 0


if __name__ == "__main__":
    sys.exit(main())
