"""tools/steps.sh, which every set-up script sources: a failure names its step
and keeps its exit code, and SETUP_CLEANUP runs however the script ends, so
that a set-up which fails while a background install runs stops that install
(tools/setup.sh starts the py-feat venv's pip beside the main one)."""
import os
import subprocess
import textwrap
import time

from helpers import REPO

SCRIPT = textwrap.dedent("""\
    set -euo pipefail
    SETUP_NAME=probe
    VENV=/nonexistent
    source "{steps}"
    step "background work"
    setsid sleep 300 > /dev/null 2>&1 &
    job=$!
    # the job is its own session (the group the cleanup kills) once setsid has run in it: on a
    # loaded machine the script could reach its failure before that, and kill no group at all
    for _ in $(seq 500); do [ "$(cut -d' ' -f6 /proc/$job/stat 2>/dev/null)" = "$job" ] && break; sleep 0.01; done
    echo "$job" > "{pidfile}"
    SETUP_CLEANUP='kill -- -"$(cat "{pidfile}")" 2>/dev/null || true'
    {clear}
    step "the failing step"
    false
    """)


def _run(tmp_path, clear=""):
    pidfile = tmp_path / "pid"
    script = tmp_path / "probe.sh"
    script.write_text(SCRIPT.format(steps=os.path.join(REPO, "tools", "steps.sh"),
                                    pidfile=pidfile, clear=clear))
    proc = subprocess.run(["bash", str(script)], capture_output=True, text=True, timeout=30)
    return proc, int(pidfile.read_text())


def _alive(pid):
    # a killed child of an exited script may linger a moment as a zombie (seconds on a
    # loaded machine: the tests run two at a time)
    for _ in range(200):
        try:
            with open("/proc/%d/stat" % pid) as f:
                if f.read().split()[2] == "Z":
                    return False
        except FileNotFoundError:
            return False
        time.sleep(0.05)
    return True


def test_a_failed_step_is_named_keeps_its_exit_code_and_stops_background_work(tmp_path):
    proc, pid = _run(tmp_path)
    try:
        assert proc.returncode == 1
        assert 'probe: FAILED at step "the failing step" (exit 1)' in proc.stderr
        assert not _alive(pid), "the background job outlived the failed set-up"
    finally:
        subprocess.run(["kill", "--", "-%d" % pid], capture_output=True)


def test_cleared_cleanup_leaves_finished_work_alone(tmp_path):
    # setup.sh clears SETUP_CLEANUP once it has waited for the job
    proc, pid = _run(tmp_path, clear='SETUP_CLEANUP=""')
    try:
        assert proc.returncode == 1
        assert _alive(pid)
    finally:
        subprocess.run(["kill", "--", "-%d" % pid], capture_output=True)
