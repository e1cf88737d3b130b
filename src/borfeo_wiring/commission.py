"""commission: measure each actuator of the face and write the file the bridge loads
(scripts/commission runs main(); docs/commissioning.md).

    rosrun borfeo commission [--axes 1,6,8 | --axes all] [--out FILE] [--plant FILE]

With --plant, no ROS: the procedure (borfeo_ros.robot.commissioning) runs against
that plant file in virtual time. Without it, against the face behind robot_bridge:
it takes the face's lease (/borfeo/lease, renewed while it runs, released at the
end), moves with /borfeo/set_expression, records what the bridge sent to the
controller (rc/command) and the raw readings (rc/return), and leaves the face at
neutral. A failure is one line and exit status 1; bad arguments exit 2.
"""

import argparse
import bisect
import hashlib
import os
import subprocess
import sys
import threading
import time

from borfeo_ros.analysis.reports.commissioning_report import write_report
from borfeo_ros.robot import nikola_protocol as proto
from borfeo_ros.robot.commissioning import CommissioningAborted, commission, save_commissioning, summary_lines
from borfeo_ros.robot.robot_file import RobotFileError, default_robot_file, load_robot, package_dir

HOLDER = "commission"
DEFAULT_RUNS_ROOT = "~/borfeo_runs"


def parse_args(argv):
    p = argparse.ArgumentParser(prog="commission", description=__doc__.split("\n\n")[0])
    p.add_argument("--axes", default="all", help="axis ids, comma-separated (1,6,8), or all (default)")
    p.add_argument("--out", default="", help="the commissioning file to write (default: "
                   "<runs_root>/commissioning/<robot name>.yaml, runs_root the ROS param /borfeo/runs_root, "
                   "else %s)" % DEFAULT_RUNS_ROOT)
    p.add_argument("--plant", default="", help="a plant file (config/plants/*.yaml): run in virtual time, no ROS")
    p.add_argument("--robot", default="", help="the robot file (default: ~robot_file, else config/nikola.yaml)")
    p.add_argument("--seed", type=int, default=0, help="the simulated plant's noise seed (with --plant)")
    p.add_argument("--no-report", action="store_true", help="skip the HTML report next to the file")
    return p.parse_args(argv)


def parse_axes(text, robot):
    if text.strip().lower() == "all":
        return [a.id for a in robot.axes]
    try:
        axes = [int(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise ValueError("--axes: expected ids like 1,6,8 or all, got %r" % text) from None
    unknown = [a for a in axes if not 1 <= a <= robot.n_axes]
    if unknown or not axes:
        raise ValueError("--axes: no such axis on %s: %s (axes are 1..%d)"
                         % (robot.name, ", ".join(map(str, unknown)) or "none given", robot.n_axes))
    return list(dict.fromkeys(axes))


def _sha256(path):
    with open(path, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()


def _git_commit():
    try:
        out = subprocess.run(["git", "-C", package_dir(), "rev-parse", "--short", "HEAD"],
                             capture_output=True, text=True, timeout=5)
    except (OSError, subprocess.SubprocessError, RuntimeError):
        return ""
    return out.stdout.strip() if out.returncode == 0 else ""


def _shown(path):
    """A path as the source text names it: from the package when inside it, else absolute."""
    path, root = os.path.abspath(path), package_dir()
    return os.path.relpath(path, root) if path.startswith(root + os.sep) else path


def command_line(prog, argv):
    """The command as typed: a script named by an absolute path came through rosrun."""
    prog = "rosrun borfeo commission" if not prog or os.path.isabs(prog) else prog
    return " ".join([prog] + list(argv))


# ---- against a plant file, in virtual time --------------------------------------------
def run_on_plant(robot, plant_path, axes, seed, command, log):
    from borfeo_ros.simface.commission_port import FEEDBACK_RATE, PlantPort
    from borfeo_ros.simface.plant import load_plant
    spec = load_plant(plant_path, robot)
    port = PlantPort(robot, spec, seed=seed)
    commit = _git_commit()
    source = ("`%s`: the simulated plant %s (sha256 %s), noise seed %d, in virtual time (readings at %g Hz, "
              "steps at the robot file's %g Hz)%s"
              % (command, _shown(plant_path),
                 _sha256(plant_path), seed, FEEDBACK_RATE, robot.controller.output_rate,
                 ", borfeo %s" % commit if commit else ""))
    return commission(port, robot, axes, log=log, source=source), port.now()


# ---- against the face, through robot_bridge -------------------------------------------
class BridgePort:
    """The commissioning port over ROS: moves through robot_bridge under the lease, and
    records the steps the bridge sent to the controller and the raw readings it returned."""

    def __init__(self, robot, client):
        import rospy
        from std_msgs.msg import String
        if robot.controller.protocol != "nikola_json":
            raise CommissioningAborted("commissioning records the controller's nikola_json topics; this robot's "
                                       "protocol is %s" % robot.controller.protocol)
        self.rospy, self.robot, self.client = rospy, robot, client
        self.lock = threading.Lock()
        self.log, self.times = [], []
        self.malformed = ""
        rospy.Subscriber(robot.controller.command_topic, String, self._on_command, queue_size=100)
        rospy.Subscriber(robot.controller.return_topic, String, self._on_return, queue_size=100)

    def _add(self, commanded, readings):
        with self.lock:
            t = self.rospy.get_time()
            self.times.append(t)
            self.log.append((t, commanded, readings))

    def _on_command(self, msg):
        try:
            self._add(proto.parse_command(msg.data, self.robot.n_axes), None)
        except proto.ProtocolError as e:
            self.malformed = "a command on %s: %s" % (self.robot.controller.command_topic, e)

    def _on_return(self, msg):
        try:
            message = proto.parse_return(msg.data, self.robot.n_axes)
        except proto.ProtocolError as e:
            self.malformed = "feedback on %s: %s" % (self.robot.controller.return_topic, e)
            return
        if message.values is not None:
            self._add(None, message.values)

    def wait_feedback(self, timeout=5.0):
        deadline = self.rospy.get_time() + timeout
        while self.rospy.get_time() < deadline and not self.rospy.is_shutdown():
            with self.lock:
                if any(r is not None for _, _, r in self.log):
                    return
            self.rospy.sleep(0.05)
        raise CommissioningAborted("no feedback: no readings on %s within %.0f s%s"
                                   % (self.rospy.resolve_name(self.robot.controller.return_topic), timeout,
                                      " (%s)" % self.malformed if self.malformed else ""))

    def move(self, values, duration=0.0):
        self.client.start_move([int(v) for v in values], duration)

    def now(self):
        return self.rospy.get_time()

    def sleep(self, seconds):
        if self.client.lost:
            raise CommissioningAborted("the face was taken back: %s" % self.client.lost)
        try:
            self.rospy.sleep(seconds)
        except self.rospy.ROSInterruptException:
            raise CommissioningAborted("interrupted (ROS is shutting down)") from None

    def samples(self, since):
        with self.lock:
            return self.log[bisect.bisect_left(self.times, since):]


def run_on_face(robot, axes, command, log):
    import rosgraph
    import rospy

    from borfeo_wiring.clients import BridgeClient
    client = BridgeClient(move_timeout=robot.controller.max_move_duration + 5.0)
    client.wait_connected(timeout=10.0)
    port = BridgePort(robot, client)
    port.wait_feedback()
    client.take_face("%s (commissioning)" % rospy.get_name())
    try:
        started = rospy.get_time()
        source = ("`%s` on the face behind %s (ROS master %s)"
                  % (command, rospy.resolve_name("borfeo/set_expression"), rosgraph.get_master_uri()))
        result = commission(port, robot, axes, log=log, source=source)
        return result, rospy.get_time() - started
    finally:
        client.release_face()


def _default_out(robot, runs_root):
    return os.path.join(os.path.expanduser(runs_root), "commissioning", robot.name + ".yaml")


def main(argv=None, prog=""):
    argv = list(sys.argv[1:] if argv is None else argv)
    args = parse_args(argv)
    command = command_line(prog, argv)
    ros = not args.plant
    try:
        if ros:
            import rosgraph
            import rospy

            from borfeo_wiring.params import resolve, runs_root
            if not rosgraph.is_master_online():
                print("commission: failed: no ROS master at %s: is robot_bridge running (roslaunch borfeo "
                      "robot.launch)? Or --plant FILE for a simulated face" % rosgraph.get_master_uri(),
                      file=sys.stderr)
                return 1
            rospy.init_node("borfeo_commission")
            robot_path = args.robot or resolve(rospy.get_param("~robot_file", "config/nikola.yaml"))
            root = runs_root()
        else:
            robot_path = args.robot or default_robot_file()
            root = DEFAULT_RUNS_ROOT
        robot = load_robot(robot_path)
        axes = parse_axes(args.axes, robot)
    except (RobotFileError, ValueError) as e:
        print("commission: %s" % e, file=sys.stderr)
        return 2
    out = args.out or _default_out(robot, root)

    def log(message):
        print(message, flush=True)

    started = time.time()
    try:
        if ros:
            result, took = run_on_face(robot, axes, command, log)
        else:
            result, took = run_on_plant(robot, args.plant, axes, args.seed, command, log)
    except (CommissioningAborted, RuntimeError, ValueError, OSError) as e:
        # RuntimeError: the bridge client's RobotUnavailable, FaceTaken, RobotFault.
        print("commission: failed: %s" % e, file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("commission: interrupted; nothing written", file=sys.stderr)
        return 1
    save_commissioning(out, result)
    for line in summary_lines(result):
        print(line)
    print("%d axes in %.0f s%s (%.0f s here); written to %s"
          % (len(result.axes), took, " of virtual time" if not ros else "", time.time() - started, out))
    if not args.no_report:
        report = os.path.splitext(out)[0] + ".report.html"
        write_report(report, result, robot)
        print("report: %s" % report)
    return 0
