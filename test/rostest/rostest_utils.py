"""Helpers for borfeo's rostest test nodes."""

import threading
import time

import rospy


class Latest:
    """Keeps the latest message of a topic and every message, with arrival times."""

    def __init__(self, topic, msg_type):
        self.lock = threading.Lock()
        self.msg = None
        self.history = []
        self.sub = rospy.Subscriber(topic, msg_type, self._cb, queue_size=200)

    def _cb(self, msg):
        with self.lock:
            self.msg = msg
            self.history.append((time.monotonic(), msg))

    def clear(self):
        with self.lock:
            self.msg = None
            self.history = []

    def wait_for(self, predicate, timeout=10.0):
        """The first latest message satisfying predicate, or None on timeout."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline and not rospy.is_shutdown():
            with self.lock:
                msg = self.msg
            if msg is not None and predicate(msg):
                return msg
            time.sleep(0.01)
        return None

    def seen(self, predicate, timeout=10.0):
        """The first message since the last clear() satisfying predicate, or None on timeout."""
        deadline = time.monotonic() + timeout
        checked = 0
        while time.monotonic() < deadline and not rospy.is_shutdown():
            with self.lock:
                new = [m for _, m in self.history[checked:]]
                checked = len(self.history)
            for m in new:
                if predicate(m):
                    return m
            time.sleep(0.01)
        return None


def clear_fault(timeout=15.0):
    """Clear the bridge's fault once its cause is gone (another publisher takes a poll of
    the master to vanish); False if it still stood after `timeout` s."""
    from std_srvs.srv import Trigger
    clear = rospy.ServiceProxy("/borfeo/clear_fault", Trigger)
    deadline = time.monotonic() + timeout
    while not clear().success:
        if time.monotonic() >= deadline:
            return False
        time.sleep(0.3)
    return True


def node_pid(name):
    """The process id of a ROS node, asked of the node itself (its getPid API)."""
    import xmlrpc.client

    import rosgraph
    uri = rosgraph.Master(rospy.get_name()).lookupNode(name)
    code, message, pid = xmlrpc.client.ServerProxy(uri).getPid(rospy.get_name())
    if code != 1:
        raise RuntimeError("%s: %s" % (name, message))
    return int(pid)


def wait_for_subscribers(pub, n=1, timeout=10.0):
    deadline = time.monotonic() + timeout
    while pub.get_num_connections() < n and time.monotonic() < deadline:
        time.sleep(0.05)
    return pub.get_num_connections() >= n


def optimize_client(action="/borfeo/optimize"):
    """The action client of the optimizer on `action`, once its server is up (within 60 s)."""
    import actionlib

    from borfeo.msg import OptimizeAction
    client = actionlib.SimpleActionClient(action, OptimizeAction)
    assert client.wait_for_server(rospy.Duration(60)), "no %s server" % action
    return client


def run_goal(test, client, timeout, **goal):
    """Send an Optimize goal and wait for its end (failing `test` past `timeout` s): (state, result)."""
    from borfeo.msg import OptimizeGoal
    client.send_goal(OptimizeGoal(**goal))
    test.assertTrue(client.wait_for_result(rospy.Duration(timeout)),
                    "the goal %s did not end (state %d)" % (goal, client.get_state()))
    return client.get_state(), client.get_result()
