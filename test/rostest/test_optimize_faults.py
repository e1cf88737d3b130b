#!/usr/bin/env python3
"""Faults during a run, as a lab would hit them, on the simulated Nikola's
pneumatic plant (lag, dead time, stiction, its own potentiometer scale,
commissioned): a covered camera, a scorer that dies, a controller that
freezes, sends garbage, reports an error, restarts slowly or in a quarter of
a second, echoes the commands, a reading glitch, a node that publishes
readings or commands besides the controller, outside commands during a trial,
a second optimizer, the operator's emergency stop, a bridge killed mid-move.

Each ends as a clear state with every trial it paid for on disk, and no
fault ever passes as a good trial: every trial logged ok was measured at
its pose, and its saved image is the commanded face (the simulated face is
rendered again from the commanded values and compared).
"""

import glob
import json
import os
import shutil
import signal
import subprocess
import tempfile
import threading
import time
import unittest

import actionlib
import cv2
import numpy as np
import rospy
import rostest
from actionlib_msgs.msg import GoalStatus
from std_msgs.msg import String
from std_srvs.srv import Trigger

from borfeo.msg import ActuatorCommand, ActuatorState, OptimizeAction, OptimizeGoal, Trial
from borfeo.srv import SetExpression
from borfeo_ros.robot import nikola_protocol
from borfeo_ros.robot.bridge_core import HOLD_FACTOR
from borfeo_ros.robot.commissioning import load_commissioning
from borfeo_ros.robot.feedback import median_pose
from borfeo_ros.robot.motion import max_steps_per_tick
from borfeo_ros.robot.robot_file import load_robot
from borfeo_ros.simface import FaceRenderer
from rostest_utils import Latest, clear_fault, node_pid

PKG = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
ROBOT = load_robot(os.path.join(PKG, "config", "nikola.yaml"))
MAX_STEP = max(max_steps_per_tick(ROBOT, ROBOT.controller.output_rate))
# The bridge's commissioning (the launch file's): readings in command units, its tolerances.
COMMISSIONING = load_commissioning(os.path.join(PKG, "config", "commissioning", "sim_nikola.yaml"), ROBOT)
TOLERANCE = [COMMISSIONING.tolerance(a.id, ROBOT.arrival_tolerance[a.id]) for a in ROBOT.axes]
# Mean absolute pixel difference between a camera frame and a noise-free
# render of the same pose: ~1.6 (sensor noise and lighting jitter); a
# prototype against neutral: 4-8.
SAME_FACE = 2.6
# A new move starts from the latest measured pose the bridge had: the test hears
# that feedback at about the same time, give or take this (s).
FEEDBACK_LAG = 0.25
# ... and may hear it after the step it led to (each topic has its own receiving thread
# here; on a loaded machine one runs behind the other by a reading): readings up to this
# long after a step count too. The fastest axis of the plant (dead time 30 ms, tau 0.12 s)
# has not followed a jump of 42 units to within the limit by then, so a jump is still seen.
READING_AFTER = 0.06


def trials_of(run_dir):
    with open(os.path.join(run_dir, "trials.jsonl")) as f:
        return [json.loads(line) for line in f]


def glob_one(root, pattern):
    """The one directory under `root` matching `pattern`."""
    found = glob.glob(os.path.join(root, pattern))
    assert len(found) == 1, found
    return found[0]


def start_scorer():
    return subprocess.Popen(["rosrun", "borfeo", "scorer_node", "_n_frames:=2"])


def stop(proc, sig=signal.SIGINT):
    if proc.poll() is None:
        proc.send_signal(sig)
        try:
            proc.wait(20)
        except subprocess.TimeoutExpired:
            proc.kill()


def pose_of(msg):
    return [int(v) for v in json.loads(msg.data)["Vals"].split(",")]


def measured_pose(msg):
    """The positions in a feedback message, in command units; None for an error report or garbage."""
    try:
        values = nikola_protocol.parse_return(msg.data, len(ROBOT.axes)).values
    except nikola_protocol.ProtocolError:
        return None
    return None if values is None else [int(round(v)) for v in COMMISSIONING.to_command_units(values)]


def at_neutral(pose):
    return pose is not None and all(abs(p - n) <= t for p, n, t in zip(pose, ROBOT.neutral, TOLERANCE))


def pose_read_lately(feedback, seconds=0.5):
    """Where the face is, as the bridge judges it: per axis the median of the last `seconds`
    of readings (the plant spikes one axis in 500 readings: about one reading in 14)."""
    now = time.monotonic()
    with feedback.lock:
        poses = [measured_pose(m) for t, m in feedback.history if t >= now - seconds]
    poses = [p for p in poses if p]
    return median_pose(poses) if poses else None


class OptimizeFaults(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_optimize_faults")
        shutil.rmtree(rospy.get_param("~runs_root"), ignore_errors=True)
        cls.client = actionlib.SimpleActionClient("/borfeo/optimize", OptimizeAction)
        assert cls.client.wait_for_server(rospy.Duration(60))
        cls.trials = Latest("/borfeo/trials", Trial)
        cls.rc = Latest("/rc/command", String)
        cls.feedback = Latest("/rc/return", String)
        cls.renderer = FaceRenderer(ROBOT, noise=0.0, lighting_jitter=0.0)
        cls.faults_tried = []

    @classmethod
    def tearDownClass(cls):
        # The figures of docs/reliability.md.
        for name, n, ok in cls.faults_tried:
            print("fault: %-32s trials %2d, ok %2d: each measured at its pose, its image the commanded face"
                  % (name, n, ok))

    def tearDown(self):
        for p in ("lens_cap", "freeze"):
            rospy.set_param("/sim_nikola/" + p, False)
        rospy.set_param("/sim_nikola/feedback_fault", "")
        rospy.set_param("/sim_nikola/error", "")
        clear_fault()          # a fault a test left (a restart, an echo, the operator's stop) is cleared

    # ---- what every run must satisfy -----------------------------------------
    def assert_trusted(self, run_dir, trials):
        """Every ok trial was measured at its pose and its image shows that pose."""
        for t in trials:
            if t["status"] != "ok":
                self.assertIsNone(t["objective"])
                continue
            self.assertEqual(len(t["measured"]), 35, "trial %d has no measured pose" % t["index"])
            off = [i + 1 for i, (m, v, tol) in enumerate(zip(t["measured"], t["values"], TOLERANCE))
                   if abs(m - v) > HOLD_FACTOR * tol]
            self.assertEqual(off, [], "trial %d was scored away from its pose on %s" % (t["index"], off))
            image = cv2.imread(os.path.join(run_dir, t["image"]))
            diff = float(np.mean(np.abs(image.astype(float) - self.renderer.render(t["values"]).astype(float))))
            self.assertLess(diff, SAME_FACE, "trial %d's image is not the commanded face (%.2f)" % (t["index"], diff))

    def assert_no_jumps(self, since, restarts=()):
        """No step on rc/command beyond the speed limit (plus the arrival
        tolerance, as a move starts from the measured pose: a step may also go
        on from where the face was measured since the previous one). A controller
        restart is (killed, answering again, the pose it restarted at): steps
        sent while it was down reached nobody; the first one after it answers
        again must start near its restart pose."""
        # The bridge's steps, and where another publisher put the face in between: a
        # step may go on from the bridge's previous one, or (a new move starts from the
        # measured pose) from the outsider's pose; it must be near one of them.
        with self.rc.lock:
            sent = [(t, pose_of(m), m._connection_header["callerid"] == "/robot_bridge")
                    for t, m in self.rc.history if t >= since]
        with self.feedback.lock:
            measured = [(t, measured_pose(m)) for t, m in self.feedback.history if t >= since - FEEDBACK_LAG]
        measured = [(t, p) for t, p in measured if p]
        down = [(killed, back) for killed, back, _ in restarts]
        sent = [(t, p, ours) for t, p, ours in sent if not any(killed <= t <= back for killed, back in down)]
        previous, outside = None, []
        for t1, b, ours in sent:
            if not ours:
                outside.append(b)
                continue
            if previous is not None:
                t0, a = previous
                restarted = [pose for _, back, pose in restarts if t0 < back <= t1]
                starts = [restarted[-1]] if restarted else [a] + outside + [
                    p for t, p in measured if t0 - FEEDBACK_LAG <= t <= t1 + READING_AFTER]
                step = min(max(abs(x - y) for x, y in zip(start, b)) for start in starts)
                if step > MAX_STEP + max(TOLERANCE):
                    self.fail("a jump of %d units on rc/command: %s" % (step, self._jump_detail(
                        t0, a, t1, b, [p for t, p in measured if t0 - FEEDBACK_LAG <= t <= t1],
                        [p for t, p in measured if t1 + READING_AFTER < t <= t1 + 1.0])))
            previous, outside = (t1, b), []

    @staticmethod
    def _jump_detail(t0, previous, t1, step, before, later):
        """Where the worst axis of a jump was: the step before, this step, the readings around."""
        axis = max(range(len(step)), key=lambda i: abs(step[i] - previous[i]))
        return "x%d %d -> %d, %.2f s after the step before; read before %s, next %s" % (
            axis + 1, previous[axis], step[axis], t1 - t0, [p[axis] for p in before[-8:]],
            [p[axis] for p in later[:8]])

    @staticmethod
    def named_while_there(node):
        """An undo that stops `node`'s process only once the bridge's fault names it
        (the master is asked once a second; the run may have ended before that)."""
        state = Latest("/borfeo/actuator_state", ActuatorState)

        def undo(proc):
            undo.seen = state.wait_for(lambda m: node in m.fault, 5) is not None
            stop(proc)
        undo.seen = False
        return undo

    def wait_for_next_trial(self):
        """Just after the run logs a trial: the face on its way back, the next pose being asked."""
        self.trials.clear()
        self.assertIsNotNone(self.trials.wait_for(lambda m: True, 60), "no trial came")

    # ---- running into a fault --------------------------------------------------
    def start_run(self, seed, trials_before_fault, n_trials=40):
        """A scorer of our own (so it can be killed) and a run that got going."""
        clear_fault()          # what the previous fault left (seen after its test ended) is not this test's
        scorer = start_scorer()
        rospy.wait_for_service("/borfeo/score", 60)
        self.trials.clear()
        self.client.send_goal(OptimizeGoal(emotion="sadness", n_trials=n_trials, n_initial=5, seed=seed))
        self.assertIsNotNone(self.trials.wait_for(lambda m: m.index >= trials_before_fault - 1, 120))
        return scorer

    def run_with(self, name, seed, trials_before_fault, inject, undo=lambda: None, n_trials=40, expect=None):
        """A run that got going, then `inject(scorer)`; returns (result, trials) once it ended
        as `expect`, with every trial it reported on disk and every ok trial trusted."""
        since = time.monotonic()
        scorer = self.start_run(seed, trials_before_fault, n_trials)
        try:
            inject(scorer)
            self.assertTrue(self.client.wait_for_result(rospy.Duration(180)))
        finally:
            undo()
            stop(scorer)
        expect = (GoalStatus.ABORTED,) if expect is None else expect
        result = self.client.get_result()
        self.assertIn(self.client.get_state(), expect, result.message if result else "no result")
        trials = trials_of(result.run_dir)
        self.assertEqual(len(trials), result.trials_done)
        self.assert_trusted(result.run_dir, trials)
        self.assert_no_jumps(since, getattr(self, "restarts", ()))
        self.faults_tried.append((name, len(trials), sum(t["status"] == "ok" for t in trials)))
        return result, trials

    def test_0_covered_camera(self):
        """No face at the pose nor at neutral: the setup is at fault, nothing is told."""
        result, trials = self.run_with("covered camera", 1, 2, lambda s: rospy.set_param("/sim_nikola/lens_cap", True))
        self.assertIn("3 trials in a row failed", result.message)
        last = trials[-3:]
        self.assertTrue(all(t["status"] == "failed" and t["failure_cause"] == "setup" for t in last))
        self.assertTrue(all("no face" in t["failure"] and t["objective"] is None for t in last))
        self.assertTrue(all(t["status"] == "ok" for t in trials[:2]))

    def test_1_scorer_killed_mid_run(self):
        result, trials = self.run_with("scorer killed", 2, 3, lambda scorer: stop(scorer, signal.SIGKILL))
        self.assertIn("in a row failed", result.message)
        failed = [t for t in trials if t["status"] == "failed"]
        self.assertEqual(len(failed), 3)
        self.assertTrue(all("scorer unavailable" in t["failure"] for t in failed))
        self.assertTrue(all(t["status"] == "ok" for t in trials[:3]))

    def assert_undisturbed(self, trials, n, robot_failures_allowed=0):
        """The run finished; no trial failed because of the robot (a loaded 2-core machine
        may still lose a frame or two: that is a setup failure, not the meddler's doing)."""
        self.assertEqual(len(trials), n)
        robot = [t for t in trials if t["failure_cause"] == "robot"]
        self.assertLessEqual(len(robot), robot_failures_allowed,
                             "the face was disturbed: %s" % [t["failure"] for t in robot])
        self.assertGreaterEqual(sum(t["status"] == "ok" for t in trials), n - 2)

    def assert_robot_failure_ends_the_run(self, result, trials, words, between_trials=False):
        """The trials in flight are robot failures (never told), everything before them ok.
        A fault the bridge can find between trials (`between_trials`: an outside publisher,
        named by the master's list within a second) may end the run with no trial in flight:
        run_with has checked that every ok trial's image shows its commanded face."""
        self.assertIn(words, result.message)
        ok = [t["status"] == "ok" for t in trials]
        tail = trials[len(ok) - ok[::-1].index(True):] if any(ok) else trials
        if not tail and between_trials:
            return
        self.assertTrue(tail, "the fault ended no trial")
        for t in tail:
            self.assertEqual((t["status"], t["failure_cause"]), ("failed", "robot"), t["failure"])
            self.assertIsNone(t["objective"])
        self.assertTrue(all(ok[:len(trials) - len(tail)]))

    def test_2_frozen_controller(self):
        result, trials = self.run_with("controller frozen", 3, 2, lambda s: rospy.set_param("/sim_nikola/freeze", True))
        self.assert_robot_failure_ends_the_run(result, trials, "stopped answering")

    def test_3_garbage_feedback(self):
        for i, fault in enumerate(("garbage", "short")):
            result, trials = self.run_with(
                "feedback: " + fault, 4 + i, 2, lambda s: rospy.set_param("/sim_nikola/feedback_fault", fault),
                undo=lambda: rospy.set_param("/sim_nikola/feedback_fault", ""))
            self.assert_robot_failure_ends_the_run(result, trials, "malformed")

    def test_4_controller_error(self):
        result, trials = self.run_with(
            "controller Error message", 6, 2, lambda s: rospy.set_param("/sim_nikola/error", "valve 7: low pressure"))
        self.assert_robot_failure_ends_the_run(result, trials, "valve 7: low pressure")
        clear_fault()

    def test_5_outside_commands_during_a_run_are_refused(self):
        """set_expression and valid /borfeo/command from other nodes while a run holds the face."""
        answers, stop_flag, n_trials = [], threading.Event(), 8
        pub = rospy.Publisher("/borfeo/command", ActuatorCommand, queue_size=5)
        happiness = rospy.ServiceProxy("/borfeo/set_expression", SetExpression)

        def meddle():
            # Until the run's second to last trial is done: after its last one the run lets
            # go of the face, and a command then is rightly taken.
            def last_trial_begun():
                return self.trials.msg is not None and self.trials.msg.index >= n_trials - 2

            while not stop_flag.is_set() and not last_trial_begun():
                answers.append(happiness(name="happiness"))
                pub.publish(ActuatorCommand(values=bytes(ROBOT.neutral), source="meddler"))
                time.sleep(0.15)

        thread = threading.Thread(target=meddle)
        result, trials = self.run_with("outside commands during settle", 7, 1, lambda s: thread.start(),
                                       undo=lambda: (stop_flag.set(), thread.join()), n_trials=n_trials,
                                       expect=(GoalStatus.SUCCEEDED,))
        self.assertGreater(len(answers), 10)
        self.assertTrue(all(not a.success and a.refused == "lease" and "in use by" in a.message for a in answers))
        self.assert_undisturbed(trials, n_trials)

    def test_6_a_second_optimizer_is_refused(self):
        second = {}

        def start_second(scorer):
            second["proc"] = subprocess.Popen(
                ["rosrun", "borfeo", "optimizer_node", "__name:=second_optimizer", "_emotion:=fear", "_n_trials:=5",
                 "_runs_root:=" + rospy.get_param("~runs_root")],
                stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
            second["out"] = second["proc"].communicate(timeout=90)[0].decode()
            # The first run held the face all along; it is cancelled once the second gave up.
            second["first_state"] = self.client.get_state()
            self.client.cancel_goal()

        result, trials = self.run_with("second optimizer", 8, 1, start_second, n_trials=40,
                                       expect=(GoalStatus.PREEMPTED,))
        self.assertEqual(second["first_state"], GoalStatus.ACTIVE, "the first run ended before the second gave up")
        self.assertNotEqual(second["proc"].returncode, 0, second["out"])
        self.assertIn("in use by /optimizer_node", second["out"])
        self.assertFalse([d for d in os.listdir(rospy.get_param("~runs_root")) if d.startswith("fear_")])
        self.assert_undisturbed(trials, result.trials_done)

    def test_7_a_direct_publisher_on_the_controller_topic(self):
        self.addCleanup(clear_fault)   # even when an assertion fails: the next test needs a clear robot
        hijacker = {}

        def hijack(scorer):
            happy = ",".join(str(v) for v in ROBOT.neutral[:31] + [200] + ROBOT.neutral[32:])
            hijacker["proc"] = subprocess.Popen(
                ["rostopic", "pub", "-r", "5", "/rc/command", "std_msgs/String",
                 "data: '{\"Command\": \"MoveAllAxes\", \"Vals\": \"%s\"}'" % happy, "__name:=hijacker"])

        named = self.named_while_there("/hijacker")
        result, trials = self.run_with("direct publisher on rc/command", 9, 2, hijack,
                                       undo=lambda: named(hijacker["proc"]))
        # The face moved by the hijacker's commands may be seen first (it does not follow the
        # bridge's); the master's list names the publisher within a second, between trials too.
        self.assert_robot_failure_ends_the_run(result, trials, "bypassing the safety gate"
                                               if "bypassing" in result.message else "does not follow",
                                               between_trials=True)
        self.assertTrue(named.seen, "the publisher was never named")

    def test_8_controller_restart_mid_run(self):
        """Kill and respawn the controller: the face restarts at neutral; no trial is scored there."""
        self.restarts = []

        feedback = Latest("/rc/return", String)

        def restart(scorer):
            killed = time.monotonic()
            subprocess.check_call(["rosnode", "kill", "/sim_nikola"])
            time.sleep(0.5)                      # the dying controller's last messages
            feedback.clear()
            self.assertIsNotNone(feedback.wait_for(lambda m: True, 60), "the controller never came back")
            self.restarts.append((killed, feedback.history[0][0], list(ROBOT.neutral)))

        # Going on after the restart or ending for it are both clear states; a trial scored
        # at the restarted face is not (assert_trusted, assert_no_jumps in run_with).
        result, trials = self.run_with("controller restart", 10, 3, restart, n_trials=10,
                                       expect=(GoalStatus.SUCCEEDED, GoalStatus.ABORTED))
        self.restarts = []
        self.assertTrue(any(t["status"] == "failed" for t in trials) or result.trials_done == 10)

    # ---- the pneumatic face and the operator ------------------------------------
    def test_9_emergency_neutral_between_trials_ends_the_run_and_holds(self):
        """The operator's stop: the run ends, its next pose is never sent, the face stays at neutral."""
        stopped = {}
        stop_service = rospy.ServiceProxy("/borfeo/emergency_neutral", Trigger)

        def emergency(scorer):
            self.wait_for_next_trial()
            self.assertTrue(stop_service().success)
            stopped["at"] = time.monotonic()       # from here on only the bridge's ramp to neutral

        result, trials = self.run_with("emergency neutral between trials", 11, 2, emergency)
        self.assertIn("emergency neutral", result.message)
        with self.rc.lock:
            after = [pose_of(m) for t, m in self.rc.history if t > stopped["at"]]
        # Only the bridge's own ramp to neutral after the stop: every step on the way there, none away.
        away = [max(abs(v - n) for v, n in zip(p, ROBOT.neutral)) for p in after]
        self.assertEqual(away, sorted(away, reverse=True), "a step after the stop went away from neutral")
        self.assertTrue(not after or after[-1] == list(ROBOT.neutral), "the ramp did not end at neutral")
        time.sleep(2.0)
        self.assertTrue(at_neutral(pose_read_lately(self.feedback)), "the face left neutral after the stop")
        refused = rospy.ServiceProxy("/borfeo/set_expression", SetExpression)(name="happiness")
        self.assertFalse(refused.success)
        self.assertEqual(refused.refused, "emergency")

    def test_10_a_reading_glitch_before_each_move_moves_nothing(self):
        """One in-range outlier on rc/return just before moves: no jump, the run goes on."""
        stop_flag = threading.Event()

        def glitches():
            k = 0
            while not stop_flag.is_set():
                k += 1
                rospy.set_param("/sim_nikola/glitch", "%d:%d" % (14, 240 - k % 2))
                time.sleep(0.7)

        thread = threading.Thread(target=glitches)
        result, trials = self.run_with("one outlier reading before moves", 12, 1, lambda s: thread.start(),
                                       undo=lambda: (stop_flag.set(), thread.join()), n_trials=8,
                                       expect=(GoalStatus.SUCCEEDED,))
        # The glitches come every 0.7 s whatever the run does: one that lands while a trial
        # holds its pose reads as the face leaving it, and that trial fails on the safe side
        # (not told); seen once in 8 trials in CI. More than that is a problem.
        self.assert_undisturbed(trials, 8, robot_failures_allowed=1)
        self.assertTrue(all("left the pose" in t["failure"] for t in trials if t["failure_cause"] == "robot"))

    def test_11_a_restart_faster_than_the_feedback_timeout_is_a_fault(self):
        """The controller drops to neutral and is silent for 0.25 s mid-move."""
        def restart(scorer):
            # mid-move: just after a trial, on the way back to neutral or to the next pose
            self.wait_for_next_trial()
            time.sleep(0.5)
            rospy.set_param("/sim_nikola/restart", 0.25 + 0.001 * (time.monotonic() % 1))

        result, trials = self.run_with("controller restart in 0.25 s", 13, 2, restart)
        self.assertIn("restart", result.message)

    def test_12_readings_that_echo_the_commands_are_a_fault(self):
        result, trials = self.run_with(
            "feedback: echo of the commands", 14, 2, lambda s: rospy.set_param("/sim_nikola/feedback_fault", "echo"),
            undo=lambda: rospy.set_param("/sim_nikola/feedback_fault", ""))
        self.assertIn("does not follow", result.message)

    def test_13_another_node_publishing_readings_is_a_fault(self):
        replay = {}

        def play(scorer):
            vals = ",".join(str(v) for v in ROBOT.neutral)
            replay["proc"] = subprocess.Popen(
                ["rostopic", "pub", "-r", "20", "/rc/return", "std_msgs/String",
                 "data: '{\"Message\": \"PotentioVals\", \"Vals\": \"%s\"}'" % vals, "__name:=replay"])

        named = self.named_while_there("/replay")
        result, trials = self.run_with("another publisher on rc/return", 15, 2, play,
                                       undo=lambda: named(replay["proc"]))
        # The replayed readings, mixed with the controller's, may trip the lag model first.
        self.assert_robot_failure_ends_the_run(result, trials, "not believed"
                                               if "not believed" in result.message else "does not follow")
        self.assertTrue(named.seen, "the publisher was never named")

    def test_14_a_killed_bridge_leaves_a_face_the_next_bridge_brings_to_neutral(self):
        """kill -9 of robot_bridge mid-move; its respawn locates the face and ramps it to neutral."""
        killed = {}

        def kill(scorer):
            self.wait_for_next_trial()
            time.sleep(0.3)
            pid = node_pid("/robot_bridge")
            killed["at"] = time.monotonic()
            os.kill(pid, signal.SIGKILL)

        # The run ends (the lease is gone with the bridge) or goes on with the new bridge: both
        # are clear states; a trial scored away from its pose is not (run_with's checks).
        result, trials = self.run_with("robot_bridge killed mid-move", 16, 2, kill, n_trials=6,
                                       expect=(GoalStatus.ABORTED, GoalStatus.SUCCEEDED))
        self.assertTrue(self.feedback.wait_for(lambda m: at_neutral(measured_pose(m)), 20),
                        "the face was not brought back to neutral after the bridge was killed")

    def test_15_a_paused_run_waits_for_the_operator_and_goes_on(self):
        """`on_robot_fault: pause` (a second optimizer, launched as a lab would). Readings that
        echo the commands over a face that stands still fault the bridge mid-move, and the
        operator clears it at once, as the face moves on to the last step sent: the bridge
        waits for it to rest (located on the way, it would fault it again). Then a controller
        Error the operator takes a while to clear: the run waits, moving nothing. Both times
        the run goes on, to its last trial."""
        n_trials, root = 10, os.path.join(rospy.get_param("~runs_root"), "paused")
        since = time.monotonic()
        state = Latest("/borfeo/actuator_state", ActuatorState)
        scorer = start_scorer()
        log = tempfile.TemporaryFile()      # read at the end; a pipe could fill and stall the node
        run = subprocess.Popen(
            ["rosrun", "borfeo", "optimizer_node", "__name:=paused_optimizer", "_emotion:=sadness",
             "_n_trials:=%d" % n_trials, "_n_initial:=5", "_seed:=17", "_on_robot_fault:=pause", "_prior:=none",
             "_report:=false", "_settle:=0.1", "_n_frames:=2", "_move_timeout:=4.0", "_runs_root:=" + root],
            stdout=log, stderr=subprocess.STDOUT)

        def fault_then_clear(param, value, words, wait):
            self.trials.clear()
            self.assertIsNotNone(self.trials.wait_for(lambda m: True, 120), "no trial came before the %s" % param)
            rospy.set_param("/sim_nikola/" + param, value)
            self.assertIsNotNone(state.wait_for(lambda m: words in m.fault, 30), "no fault came of the " + param)
            rospy.set_param("/sim_nikola/" + param, "")
            if wait:
                with self.rc.lock:
                    sent = len(self.rc.history)
                time.sleep(wait)
                self.assertIsNone(run.poll(), "the run ended under a fault it was told to wait out")
                self.assertIn(words, state.msg.fault, "the fault went away by itself")
                with self.rc.lock:
                    self.assertEqual(len(self.rc.history), sent, "the face was moved under the fault")
            self.assertTrue(clear_fault())

        try:
            fault_then_clear("feedback_fault", "echo", "does not follow", 0.0)
            fault_then_clear("error", "valve 7: low pressure", "valve 7", 3.0)
            run.wait(180)
        finally:
            stop(run)
            stop(scorer)
        log.seek(0)
        out = log.read().decode()
        self.assertEqual(run.returncode, 0, out[-3000:])
        self.assertEqual(out.count("paused until it is cleared"), 2, out[-3000:])
        self.assertEqual(out.count("the run goes on"), 2)
        run_dir = glob_one(root, "sadness_*")
        trials = trials_of(run_dir)
        self.assertEqual(len(trials), n_trials)
        # a fault on a trial's move fails it; one on the way back to neutral comes between two trials
        failed = [t for t in trials if t["status"] != "ok"]
        self.assertLessEqual(len(failed), 2, [t["failure"] for t in failed])
        self.assertTrue(all(t["failure_cause"] == "robot" for t in failed), [t["failure"] for t in failed])
        self.assert_trusted(run_dir, trials)
        self.assert_no_jumps(since)
        self.faults_tried.append(("paused for 2 faults, cleared", len(trials), len(trials) - len(failed)))


if __name__ == "__main__":
    rostest.rosrun("borfeo", "optimize_faults", OptimizeFaults)
