"""What the live console costs a run: seconds per trial and camera rate, with and without it.

Runs `roslaunch borfeo optimize.launch` on the simulated robot (its own
roscore on a spare port) in interleaved pairs: web:=false, then web:=true
with three headless Chromium windows on the console for the whole run
(opened, and given time to settle, before the goal is sent). Per
run it reports the seconds per trial (from the trial stamps in trials.jsonl:
the whole cycle, moves and scoring included), the camera rate seen by a
subscriber during the run, and the CPU seconds web_node itself used per
trial (from /proc). The overhead is the paired difference of the means.

    source tools/env.sh
    python benchmarks/web_overhead.py --trials 40 --pairs 2

A plain script: it prints figures, it asserts nothing.
"""

import argparse
import datetime
import glob
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "test", "unit"))


def children(pid):
    """Every process below `pid` (from /proc)."""
    parents = {}
    for d in os.listdir("/proc"):
        if d.isdigit():
            try:
                with open("/proc/%s/stat" % d) as f:
                    parents[int(d)] = int(f.read().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                pass
    out, todo = [], [pid]
    while todo:
        p = todo.pop()
        kids = [c for c, pp in parents.items() if pp == p]
        out += kids
        todo += kids
    return out


def cpu_seconds(pid):
    with open("/proc/%d/stat" % pid) as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def find_node(root_pid, name):
    for p in children(root_pid):
        try:
            with open("/proc/%d/cmdline" % p, "rb") as f:
                if ("__name:=%s" % name).encode() in f.read():
                    return p
        except OSError:
            pass
    return None


def probe_camera(port, seconds):
    """Subprocess: count /camera/image_raw frames for `seconds`; prints the rate."""
    code = ("import rospy, time\nfrom sensor_msgs.msg import Image\n"
            "rospy.init_node('web_overhead_probe', anonymous=True)\nn = [0]\n"
            "rospy.Subscriber('/camera/image_raw', Image, lambda m: n.__setitem__(0, n[0] + 1), queue_size=1,"
            " buff_size=2 ** 24)\ntime.sleep(2.0)\nn[0] = 0\nt0 = time.monotonic()\ntime.sleep(%f)\n"
            "print(n[0] / (time.monotonic() - t0))\n" % seconds)
    env = dict(os.environ, ROS_MASTER_URI="http://localhost:%d" % port)
    return subprocess.Popen([sys.executable, "-c", code], env=env, stdout=subprocess.PIPE, text=True)


def send_goal(args):
    """Subprocess: one actionlib goal on /borfeo/optimize, waited for."""
    code = ("import actionlib, rospy\nfrom borfeo.msg import OptimizeAction, OptimizeGoal\n"
            "rospy.init_node('web_overhead_goal', anonymous=True)\n"
            "c = actionlib.SimpleActionClient('/borfeo/optimize', OptimizeAction)\n"
            "assert c.wait_for_server(rospy.Duration(60))\n"
            "c.send_goal(OptimizeGoal(emotion=%r, n_trials=%d, seed=%d))\n"
            "c.wait_for_result(rospy.Duration(%f))\nprint(c.get_result().run_dir)\n"
            % (args.emotion, args.trials, args.seed, args.timeout))
    env = dict(os.environ, ROS_MASTER_URI="http://localhost:%d" % args.port)
    return subprocess.Popen([sys.executable, "-c", code], env=env, stdout=subprocess.PIPE, text=True)


def one_run(args, web, root):
    """The optimizer waits for a goal; with web, three browsers open the console
    and settle first; then the goal is sent and the run measured."""
    env = dict(os.environ, ROS_MASTER_URI="http://localhost:%d" % args.port)
    cmd = ["roslaunch", "-p", str(args.port), "borfeo", "optimize.launch", "settle:=%g" % args.settle,
           "runs_root:=" + root, "web:=%s" % ("true" if web else "false"), "web_port:=%d" % args.web_port]
    log = open(os.path.join(root, "launch.log"), "w")
    proc = subprocess.Popen(cmd, env=env, stdout=log, stderr=subprocess.STDOUT)
    browsers, web_pid, cpu = [], None, None
    try:
        if web:
            from web_browser import new_browser
            deadline = time.monotonic() + 60
            while web_pid is None and time.monotonic() < deadline:
                time.sleep(0.5)
                web_pid = find_node(proc.pid, "web_node")
            for _ in range(args.browsers):
                b = new_browser()
                b.get("http://127.0.0.1:%d/" % args.web_port)
                browsers.append(b)
        time.sleep(args.warmup)
        goal = send_goal(args)
        deadline = time.monotonic() + 120
        while not glob.glob(os.path.join(root, "%s_*" % args.emotion, "trials.jsonl")):
            if time.monotonic() > deadline or proc.poll() is not None:
                raise RuntimeError("the run did not start; see %s" % log.name)
            time.sleep(0.2)
        chrome = [p for b in browsers for p in children(b.service.process.pid)]
        cpu0, t0 = (cpu_seconds(web_pid) if web_pid else None), time.monotonic()
        chrome0 = sum(cpu_seconds(p) for p in chrome)
        camera = probe_camera(args.port, args.camera_seconds)
        rate = float(camera.communicate(timeout=args.camera_seconds + 60)[0].strip() or "nan")
        run_dir = goal.communicate(timeout=args.timeout)[0].strip()
        if web_pid:
            cpu = (cpu_seconds(web_pid) - cpu0, time.monotonic() - t0,
                   sum(cpu_seconds(p) for p in chrome) - chrome0)
    finally:
        for b in browsers:
            b.quit()
        proc.terminate()
        proc.wait(60)
        log.close()
    with open(os.path.join(run_dir, "trials.jsonl")) as f:
        trials = [json.loads(line) for line in f]
    stamps = [datetime.datetime.strptime(t["stamp"], "%Y-%m-%dT%H:%M:%S.%fZ").timestamp() for t in trials]
    cycle = np.diff(stamps)[args.skip:]
    return {"web": web, "trials": len(trials), "cycle": cycle, "camera_hz": rate, "web_cpu": cpu}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--emotion", default="sadness")
    ap.add_argument("--trials", type=int, default=40)
    ap.add_argument("--pairs", type=int, default=2, help="interleaved (off, on) pairs of runs")
    ap.add_argument("--browsers", type=int, default=3, help="browsers on the console during a web run")
    ap.add_argument("--settle", type=float, default=0.0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--skip", type=int, default=2, help="first trial cycles left out (start-up)")
    ap.add_argument("--camera-seconds", type=float, default=30.0)
    ap.add_argument("--warmup", type=float, default=8.0, help="s between start-up (and browsers) and the goal")
    ap.add_argument("--port", type=int, default=11931)
    ap.add_argument("--web-port", type=int, default=18931)
    ap.add_argument("--timeout", type=float, default=1800)
    args = ap.parse_args(argv)
    results = []
    for pair in range(args.pairs):
        for web in (False, True):
            root = tempfile.mkdtemp(prefix="borfeo_web_overhead_")
            r = one_run(args, web, root)
            results.append(r)
            cpu = r["web_cpu"]
            print("pair %d web=%-5s trials=%d  s/trial mean %.4f median %.4f  camera %.1f Hz%s" % (
                pair, web, r["trials"], r["cycle"].mean(), np.median(r["cycle"]), r["camera_hz"],
                "  CPU: web_node %.1f%%, the browsers %.1f%% of a core" % (
                    100 * cpu[0] / cpu[1], 100 * cpu[2] / cpu[1]) if cpu else ""),
                flush=True)
    off = [r for r in results if not r["web"]]
    on = [r for r in results if r["web"]]
    diffs = [b["cycle"].mean() - a["cycle"].mean() for a, b in zip(off, on)]
    pooled_sd = np.sqrt(np.mean([r["cycle"].var(ddof=1) / len(r["cycle"]) for r in results]))
    print("\nconsole with %d browsers adds %+.1f ms per trial (pairs: %s; one run's mean +- %.1f ms)" % (
        args.browsers, 1000 * np.mean(diffs), ", ".join("%+.1f" % (1000 * d) for d in diffs), 1000 * pooled_sd))
    print("camera rate: %.2f Hz without, %.2f Hz with the console" % (
        np.mean([r["camera_hz"] for r in off]), np.mean([r["camera_hz"] for r in on])))
    cpus = [r["web_cpu"] for r in on if r["web_cpu"]]
    if cpus:
        per_trial = [1000 * c[0] / c[1] * r["cycle"].mean() for c, r in zip(cpus, on)]
        print("CPU: web_node %.1f ms per trial (%.1f%% of one core), the browsers %.1f%% of one core" % (
            np.mean(per_trial), 100 * np.mean([c[0] / c[1] for c in cpus]),
            100 * np.mean([c[2] / c[1] for c in cpus])))


if __name__ == "__main__":
    main()
