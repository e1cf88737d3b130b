"""The scorer's frames by stamp: never an older frame, the camera's silence bounded."""
import threading
import time
from types import SimpleNamespace

from borfeo_ros.scoring.frame_buffer import FrameBuffer


def frame(stamp):
    return SimpleNamespace(stamp=stamp)


def buffer(size=5):
    return FrameBuffer(size, stamp_of=lambda f: f.stamp)


def test_frames_older_than_not_before_are_never_returned():
    fb = buffer()
    for s in (1.0, 2.0, 3.0, 4.0):
        fb.add(frame(s))
    assert [f.stamp for f in fb.wait(2, 2.5, timeout=0.0)] == [3.0, 4.0]


def test_a_scoring_waits_for_new_frames():
    fb = buffer()
    fb.add(frame(1.0))

    def camera():
        for s in (2.0, 3.0):
            time.sleep(0.05)
            fb.add(frame(s))
    threading.Thread(target=camera).start()
    assert [f.stamp for f in fb.wait(2, 1.5, timeout=5.0)] == [2.0, 3.0]


def test_a_silent_camera_returns_what_there_is_when_the_clock_runs_out():
    now = [0.0]

    def clock():
        now[0] += 0.5                      # every look at the clock: half a second later
        return now[0]

    fb = FrameBuffer(5, clock=clock, stamp_of=lambda f: f.stamp)
    fb.add(frame(10.0))
    got = fb.wait(3, 9.0, timeout=2.0)
    assert [f.stamp for f in got] == [10.0] and now[0] >= 2.0


def test_the_buffer_keeps_its_size_and_a_stop_ends_the_wait():
    fb = buffer(size=3)
    for s in range(6):
        fb.add(frame(float(s)))
    assert fb.size == 3 and [f.stamp for f in fb.wait(5, 0.0, timeout=0.0)] == [3.0, 4.0, 5.0]
    assert fb.wait(2, 100.0, timeout=60.0, stopped=lambda: True) == []
    assert fb.nearest(lambda f: abs(f.stamp - 4.2)).stamp == 4.0
    assert buffer().nearest(lambda f: 0.0) is None
