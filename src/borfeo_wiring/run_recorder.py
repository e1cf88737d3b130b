"""run_recorder: `record:=true` on optimize.launch; rosbag of the run, into its run directory.

Runs `rosbag record` on ~topics from the start, into
<runs_root>/bags/<emotion>_<stamp>.bag, and moves the closed bag to
<run dir>/run.bag when the run ends (borfeo_ros.run.bag says how the run
directory is found). ~emotion and ~resume only name the bag and point at a
resumed run; ~lz4 (false: camera frames hardly compress) compresses it.

The node's body; nodes/run_recorder is its entry point.
"""

import os
import signal
import subprocess
import time

import roslib.packages
import rospy

from borfeo_ros.run.bag import RunWatch, place_bag, staging_path
from borfeo_wiring.params import runs_root


class Recording:
    """One `rosbag record` process writing one bag."""

    def __init__(self, topics, path, lz4):
        record = roslib.packages.find_node("rosbag", "record")
        if not record:
            raise RuntimeError("rosbag's record is not installed (Debian: python3-rosbag; Noetic: ros-noetic-rosbag)")
        cmd = [record[0], "-O", path, "__name:=%s_bag" % rospy.get_name().lstrip("/").replace("/", "_")]
        if lz4:
            cmd.append("--lz4")
        self.path = path
        self.proc = subprocess.Popen(cmd + list(topics))

    def stop(self):
        """SIGINT, as at Ctrl-C (rosbag then closes the bag); escalate if it hangs."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
        try:
            self.proc.wait(10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()


def main():
    rospy.init_node("run_recorder")
    topics = [str(t) for t in rospy.get_param("~topics", [])]
    if not topics:
        rospy.logfatal("run_recorder: ~topics is empty or not set (the topics to record, a list)")
        raise SystemExit(2)
    root = runs_root()
    emotion = str(rospy.get_param("~emotion", ""))
    resume = os.path.expanduser(str(rospy.get_param("~resume", "")))
    lz4 = bool(rospy.get_param("~lz4", False))
    server = not emotion and not resume  # an actionlib server: one bag per goal

    def start():
        since = time.time()
        rec = Recording(topics, staging_path(root, emotion), lz4)
        rospy.loginfo("run_recorder: recording %d topics to %s", len(topics), rec.path)
        return rec, RunWatch(root, since, resume)

    def finish(rec, watch, why):
        rec.stop()
        run_dir = watch.run_dir()
        if run_dir is None:
            rospy.logwarn("run_recorder: %s; no single run directory appeared under %s, the bag stays at %s",
                          why, root, rec.path)
            return
        placed = place_bag(rec.path, run_dir)
        if placed is None:
            rospy.logerr("run_recorder: rosbag left no file at %s", rec.path)
        else:
            rospy.loginfo("run_recorder: %s; bag at %s", why, placed)

    rec, watch = start()
    while not rospy.is_shutdown():
        time.sleep(0.5)
        if rec.proc.poll() is not None:
            if not rospy.is_shutdown():  # at shutdown rosbag gets the launch's SIGINT too
                rospy.logerr("run_recorder: rosbag record exited (code %s)", rec.proc.returncode)
            break
        run_dir = watch.run_dir()
        if run_dir is not None and watch.ended(run_dir):
            finish(rec, watch, "run ended")
            rec = None
            if not server:
                break
            rec, watch = start()
    if rec is not None:
        finish(rec, watch, "shut down")
    rospy.spin()  # an ended run: wait for the launch to end
