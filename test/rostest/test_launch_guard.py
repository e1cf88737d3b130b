#!/usr/bin/env python3
"""A second launch against a running run, and launches that lack what they need.

Launch A (`roslaunch borfeo optimize.launch emotion:=surprise n_trials:=12`, the ideal
plant) runs on this test's master. While it does:
- launch B (fear, same namespace) is refused before it registers anything: its message
  names what runs and who holds the face, A's nodes keep their pids;
- launch C in namespace face3 with a runs root under a file, or with web:=true on a port
  another server holds, is refused by the same check: no node of face3 ever exists,
  nothing is published on its rc/command;
- an optimizer_node with a bad runs root in namespace idle (a face with its bridge)
  refuses in one line, and no command leaves that bridge;
- launch D in namespace face4 with a mistyped emotion passes the pre-launch check
  (another namespace is another face) and ends in the optimizer's one-line refusal,
  without "REQUIRED process ... has died".
Then A finishes all 12 trials: outcome done.
"""

import glob
import os
import shutil
import signal
import socket
import subprocess
import tempfile
import time
import unittest

import rosgraph
import rospy
import rostest
import yaml
from std_msgs.msg import String

from borfeo.msg import Trial
from borfeo_wiring.launch_check import Master
from rostest_utils import Latest, node_pid

RUN_A = ["emotion:=surprise", "n_trials:=12", "plant:=config/plants/ideal.yaml", "settle:=0.2", "n_frames:=2"]
A_NODES = ["/sim_nikola", "/robot_bridge", "/health_monitor", "/scorer_node", "/optimizer_node"]


def launch(args, namespace=None, timeout=90):
    """A roslaunch of optimize.launch to its end: (exit status, what it printed)."""
    env = dict(os.environ)
    if namespace:
        env["ROS_NAMESPACE"] = namespace
    proc = subprocess.run(["roslaunch", "borfeo", "optimize.launch"] + args, stdout=subprocess.PIPE,
                          stderr=subprocess.STDOUT, env=env, timeout=timeout)
    return proc.returncode, proc.stdout.decode(errors="replace")


def registered():
    """Every node name the master knows."""
    state = rosgraph.Master(rospy.get_name()).getSystemState()
    return {node for kind in state for _, nodes in kind for node in nodes}


def answering(prefix):
    """The registered nodes under `prefix` that still answer (a killed node's registration can stay)."""
    master = rosgraph.Master(rospy.get_name())
    return {n for n in registered() if n.startswith(prefix) and Master.ping(master.lookupNode(n)) is not None}


class LaunchGuard(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_launch_guard")
        cls.root = os.path.join(rospy.get_param("~runs_root"), "a")
        shutil.rmtree(cls.root, ignore_errors=True)
        cls.scratch = tempfile.mkdtemp(prefix="launch_guard_")
        cls.trials = Latest("/borfeo/trials", Trial)
        cls.a_log = open(os.path.join(cls.scratch, "a.log"), "w+")
        cls.a = subprocess.Popen(["roslaunch", "borfeo", "optimize.launch", "runs_root:=" + cls.root] + RUN_A,
                                 stdout=cls.a_log, stderr=subprocess.STDOUT)
        assert cls.trials.wait_for(lambda m: m.index >= 2, timeout=240), "run A made no trials"

    @classmethod
    def tearDownClass(cls):
        if cls.a.poll() is None:
            cls.a.send_signal(signal.SIGINT)
            cls.a.wait(60)
        cls.a_log.close()
        shutil.rmtree(cls.scratch, ignore_errors=True)

    def test_1_a_second_launch_is_refused_before_it_registers_anything(self):
        pids = {name: node_pid(name) for name in A_NODES}
        before = registered()
        self.assertLess(self.trials.msg.index, 11, "run A ended before the second launch was tried")
        status, said = launch(["emotion:=fear", "plant:=config/plants/ideal.yaml", "runs_root:=" + self.root])
        self.assertNotEqual(status, 0, said)
        refusal = [line for line in said.splitlines() if line.startswith("borfeo: refused: ")]
        self.assertEqual(len(refusal), 1, said)
        self.assertIn("borfeo already runs in namespace / of the master at %s" % rosgraph.get_master_uri(),
                      refusal[0])
        for name in A_NODES:
            self.assertIn(name, refusal[0])
        self.assertIn("/optimizer_node (a surprise run of 12 trials)", refusal[0])
        self.assertIn("/robot_bridge (the face held by /optimizer_node (surprise run))", refusal[0])
        self.assertIn("kill -INT %d" % self.a.pid, refusal[0])
        self.assertIn("borfeo: nothing of this launch was started", said)
        self.assertEqual({name: node_pid(name) for name in A_NODES}, pids)
        # Only this check's own anonymous node came and went (it read who holds the face).
        self.assertEqual({n for n in registered() - before if not n.startswith("/borfeo_launch_check")}, set())

    def test_2_the_same_names_in_another_namespace_are_no_conflict(self):
        check = ["rosrun", "borfeo", "launch_check", "--nodes", "sim_nikola,robot_bridge,optimizer_node"]
        proc = subprocess.run(check, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                              env=dict(os.environ, ROS_NAMESPACE="face2"))
        self.assertEqual(proc.returncode, 0, proc.stderr)
        self.assertIn(b"none of /face2/sim_nikola, /face2/robot_bridge, /face2/optimizer_node runs", proc.stdout)
        proc = subprocess.run(check, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        self.assertEqual(proc.returncode, 2)

    def test_3_a_runs_root_under_a_file_is_refused_before_anything_starts(self):
        afile = os.path.join(self.scratch, "notes.txt")
        with open(afile, "w") as f:
            f.write("not a folder\n")
        commands = Latest("/face3/rc/command", String)
        status, said = launch(["emotion:=fear", "plant:=config/plants/ideal.yaml", "runs_root:=%s/runs" % afile],
                              namespace="face3")
        self.assertNotEqual(status, 0, said)
        self.assertIn("borfeo: refused: runs_root %s/runs: %s is a file, so no folder can be made under it"
                      % (afile, afile), said)
        self.assertNotIn("borfeo already runs", said)          # face3 is another face: no conflict
        time.sleep(1.0)
        self.assertEqual(commands.history, [])
        self.assertEqual({n for n in registered() if n.startswith("/face3/")}, set())

    def test_4_a_console_that_cannot_bind_its_port_fails_the_launch(self):
        taken = socket.socket()
        taken.bind(("127.0.0.1", 0))
        taken.listen(1)
        port = taken.getsockname()[1]
        try:
            status, said = launch(["emotion:=fear", "web:=true", "web_port:=%d" % port, "runs_root:=" + self.root],
                                  namespace="face3")
        finally:
            taken.close()
        self.assertNotEqual(status, 0, said)
        self.assertIn("borfeo: refused: web_port %d on 127.0.0.1 cannot be bound" % port, said)
        self.assertEqual({n for n in registered() if n.startswith("/face3/")}, set())

    def test_5_an_optimizer_with_a_bad_runs_root_moves_nothing(self):
        afile = os.path.join(self.scratch, "notes.txt")
        with open(afile, "w") as f:
            f.write("not a folder\n")
        commands = Latest("/idle/rc/command", String)
        time.sleep(1.0)                       # the subscription is connected before the optimizer starts
        proc = subprocess.run(["rosrun", "borfeo", "optimizer_node", "__ns:=idle", "_emotion:=sadness",
                               "_runs_root:=%s/runs" % afile], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                              timeout=60)
        said = proc.stdout.decode(errors="replace")
        self.assertEqual(proc.returncode, 2, said)
        self.assertIn("optimizer: refused: runs_root %s/runs: %s is a file" % (afile, afile), said)
        errors = [line for line in said.splitlines() if "[FATAL]" in line or "[ERROR]" in line or "Traceback" in line]
        self.assertEqual(len(errors), 1, said)           # the refusal, and nothing else went wrong
        time.sleep(1.0)
        self.assertEqual(commands.history, [])

    def test_6_a_mistyped_argument_ends_the_launch_in_one_line(self):
        status, said = launch(["emotion:=sadnes", "plant:=config/plants/ideal.yaml", "runs_root:=" + self.root],
                              namespace="face4", timeout=120)
        refusal = [line for line in said.splitlines() if "optimizer: refused:" in line]
        self.assertEqual(len(refusal), 1, said)
        self.assertIn("emotion 'sadnes' is not one of anger, disgust", refusal[0])
        self.assertNotIn("REQUIRED process", said)
        self.assertNotIn("borfeo: refused", said)              # the pre-launch check saw another face's names
        self.assertEqual(answering("/face4/"), set())

    def test_7_the_first_run_finishes_all_its_trials(self):
        self.assertEqual(self.a.wait(300), 0)
        self.a_log.seek(0)
        said = self.a_log.read()
        self.assertNotIn("new node registered with same name", said)
        self.assertNotIn("REQUIRED process", said)
        runs = glob.glob(os.path.join(self.root, "surprise_*", "outcome.yaml"))
        self.assertEqual(len(runs), 1, runs)
        with open(runs[0]) as f:
            outcome = yaml.safe_load(f)
        self.assertEqual((outcome["outcome"], outcome["trials_done"]), ("done", 12), outcome)


if __name__ == "__main__":
    rostest.rosrun("borfeo", "test_launch_guard", LaunchGuard)
