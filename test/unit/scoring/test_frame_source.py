import cv2
import numpy as np
import pytest

from borfeo_ros.scoring.frame_source import (
    Backoff,
    DeviceSource,
    ImageFolderSource,
    RateMeter,
    SourceError,
    VideoFileSource,
    make_source,
)


def write_video(path, n=6, size=(64, 48)):
    out = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 10, size)
    for i in range(n):
        out.write(np.full((size[1], size[0], 3), i * 40, np.uint8))
    out.release()


def test_make_source_picks_the_kind(tmp_path):
    assert isinstance(make_source("0"), DeviceSource)
    assert isinstance(make_source("/dev/video3"), DeviceSource)
    assert isinstance(make_source(str(tmp_path)), ImageFolderSource)
    assert isinstance(make_source(str(tmp_path / "x.mp4")), VideoFileSource)


def test_video_file_loops(tmp_path):
    path = tmp_path / "v.avi"
    write_video(path)
    src = make_source(str(path))
    src.open()
    frames = [src.read() for _ in range(14)]    # more than the 6 in the file
    assert all(f.shape == (48, 64, 3) for f in frames)
    assert abs(int(frames[6].mean()) - int(frames[0].mean())) < 5
    src.close()


def test_video_without_loop_ends_with_a_clear_error(tmp_path):
    path = tmp_path / "v.avi"
    write_video(path, n=2)
    src = make_source(str(path), loop=False)
    src.open()
    src.read(), src.read()
    with pytest.raises(SourceError, match="no more frames"):
        src.read()


def test_image_folder_in_name_order(tmp_path):
    for i in (2, 0, 1):
        cv2.imwrite(str(tmp_path / ("f%d.png" % i)), np.full((8, 8, 3), i * 100, np.uint8))
    (tmp_path / "notes.txt").write_text("not an image")
    src = make_source(str(tmp_path))
    src.open()
    assert [int(src.read().mean()) for _ in range(4)] == [0, 100, 200, 0]


def test_missing_sources_fail_clearly(tmp_path):
    with pytest.raises(SourceError, match="no such video file"):
        make_source(str(tmp_path / "none.mp4")).open()
    with pytest.raises(SourceError, match="no images"):
        make_source(str(tmp_path)).open()
    with pytest.raises(SourceError, match="cannot open camera"):
        DeviceSource("/dev/video-none").open()


def test_backoff_and_rate():
    b = Backoff(0.5, 4.0)
    assert [b.next() for _ in range(5)] == [0.5, 1.0, 2.0, 4.0, 4.0]
    b.reset()
    assert b.next() == 0.5
    m = RateMeter(window=10.0)
    for k in range(11):
        m.tick(k * 0.1)
    assert m.rate() == pytest.approx(10.0)
