"""Where camera frames come from: a V4L2 webcam, a video file, an image folder.

Scores are only repeatable when the camera does not adapt between trials,
so a webcam's exposure, white balance, focus and zoom can be fixed (the
published setup fixed them with v4l2-ctl); where the driver refuses a
setting, `open` reports it instead of failing.
"""

import glob
import os
import time

import cv2

IMAGE_EXTENSIONS = (".png", ".jpg", ".jpeg", ".bmp")


class SourceError(RuntimeError):
    """The source cannot be opened or stopped delivering frames."""


class DeviceSource:
    """A V4L2 camera by index (0) or path (/dev/video0)."""

    def __init__(self, device, width=640, height=480, fps=30.0, mjpg=True, exposure=None,
                 white_balance=None, focus=None, zoom=None):
        self.device = device
        self.settings = dict(width=width, height=height, fps=fps, mjpg=mjpg, exposure=exposure,
                             white_balance=white_balance, focus=focus, zoom=zoom)
        self.cap = None
        self.loop = False

    def describe(self):
        """What it reads, for messages."""
        return "camera %s" % self.device

    def open(self):
        """Open the device; returns notes on settings the driver refused."""
        s = self.settings
        self.cap = cv2.VideoCapture(self.device, cv2.CAP_V4L2)
        if not self.cap.isOpened():
            raise SourceError("cannot open camera %s" % self.device)
        notes = []

        def setting(prop, value, label):
            if value is None:
                return
            if not self.cap.set(prop, value):
                notes.append("%s=%s refused by the driver" % (label, value))

        if s["mjpg"]:
            setting(cv2.CAP_PROP_FOURCC, cv2.VideoWriter_fourcc(*"MJPG"), "MJPG")
        setting(cv2.CAP_PROP_FRAME_WIDTH, s["width"], "width")
        setting(cv2.CAP_PROP_FRAME_HEIGHT, s["height"], "height")
        setting(cv2.CAP_PROP_FPS, s["fps"], "fps")
        if s["exposure"] is not None:
            setting(cv2.CAP_PROP_AUTO_EXPOSURE, 1, "manual exposure")   # V4L2: 1 = manual
            setting(cv2.CAP_PROP_EXPOSURE, s["exposure"], "exposure")
        if s["white_balance"] is not None:
            setting(cv2.CAP_PROP_AUTO_WB, 0, "manual white balance")
            setting(cv2.CAP_PROP_WB_TEMPERATURE, s["white_balance"], "white_balance")
        if s["focus"] is not None:
            setting(cv2.CAP_PROP_AUTOFOCUS, 0, "manual focus")
            setting(cv2.CAP_PROP_FOCUS, s["focus"], "focus")
        setting(cv2.CAP_PROP_ZOOM, s["zoom"], "zoom")
        return notes

    def read(self):
        """The next frame (BGR); SourceError when the camera delivers none."""
        ok, frame = self.cap.read() if self.cap is not None else (False, None)
        if not ok or frame is None:
            raise SourceError("camera %s delivered no frame" % self.device)
        return frame

    def close(self):
        """Release the device (again is harmless)."""
        if self.cap is not None:
            self.cap.release()
            self.cap = None


class VideoFileSource(DeviceSource):
    """Replays a recorded video, looping by default."""

    def __init__(self, path, loop=True):
        super().__init__(path)
        self.loop = loop

    def describe(self):
        """What it reads, for messages."""
        return "video %s" % self.device

    def open(self):
        """Open the file; returns no notes (a file has no settings to refuse)."""
        if not os.path.isfile(self.device):
            raise SourceError("no such video file: %s" % self.device)
        self.cap = cv2.VideoCapture(self.device)
        if not self.cap.isOpened():
            raise SourceError("cannot decode video %s" % self.device)
        return []

    def native_fps(self):
        """The frame rate the file was recorded at, or None when it does not say."""
        fps = self.cap.get(cv2.CAP_PROP_FPS) if self.cap is not None else 0
        return fps if fps and fps > 0 else None

    def read(self):
        """The next frame, from the start again at the end when looping; SourceError once it runs out."""
        ok, frame = self.cap.read()
        if not ok and self.loop:
            self.cap.set(cv2.CAP_PROP_POS_FRAMES, 0)
            ok, frame = self.cap.read()
        if not ok or frame is None:
            raise SourceError("video %s has no more frames" % self.device)
        return frame


class ImageFolderSource:
    """Replays the images of a folder in name order, looping by default."""

    def __init__(self, path, loop=True):
        self.path = path
        self.loop = loop
        self.files = []
        self.i = 0

    def describe(self):
        """What it reads, for messages."""
        return "image folder %s" % self.path

    def open(self):
        """List the folder's images, in name order; returns no notes."""
        self.files = sorted(f for f in glob.glob(os.path.join(self.path, "*"))
                            if f.lower().endswith(IMAGE_EXTENSIONS))
        if not self.files:
            raise SourceError("no images (%s) in %s" % ("/".join(IMAGE_EXTENSIONS), self.path))
        self.i = 0
        return []

    def read(self):
        """The next image, from the first again at the end when looping; SourceError once it runs out."""
        if self.i >= len(self.files):
            if not self.loop:
                raise SourceError("image folder %s has no more images" % self.path)
            self.i = 0
        frame = cv2.imread(self.files[self.i], cv2.IMREAD_COLOR)
        name = self.files[self.i]
        self.i += 1
        if frame is None:
            raise SourceError("cannot read image %s" % name)
        return frame

    def close(self):
        """Nothing to release."""


def make_source(spec, loop=True, **camera_settings):
    """A source from a device index ("0"), a device path, a video file or a folder."""
    spec = str(spec)
    if spec.isdigit():
        return DeviceSource(int(spec), **camera_settings)
    if spec.startswith("/dev/"):
        return DeviceSource(spec, **camera_settings)
    if os.path.isdir(spec):
        return ImageFolderSource(spec, loop=loop)
    return VideoFileSource(spec, loop=loop)


def source_problem(spec):
    """'' when the source make_source(spec) opens is there (a device node, a video file, a folder
    with images); else what is missing. Nothing is opened: a launch checks before it starts."""
    spec = str(spec)
    if spec.isdigit() or spec.startswith("/dev/"):
        path = "/dev/video%s" % spec if spec.isdigit() else spec
        return "" if os.path.exists(path) else "there is no camera device %s" % path
    if os.path.isdir(spec):
        if any(f.lower().endswith(IMAGE_EXTENSIONS) for f in os.listdir(spec)):
            return ""
        return "the folder %s holds no images (%s)" % (spec, ", ".join(IMAGE_EXTENSIONS))
    return "" if os.path.isfile(spec) else "there is no video file %s" % spec


class Backoff:
    """Reconnection delays: doubling from `first` up to `cap` seconds."""

    def __init__(self, first=0.5, cap=10.0):
        self.first, self.cap = first, cap
        self.delay = first

    def next(self):
        """The delay to wait now; the next one doubles, up to the cap."""
        d = self.delay
        self.delay = min(self.cap, self.delay * 2)
        return d

    def reset(self):
        """Start again from the first delay (after a success)."""
        self.delay = self.first


class RateMeter:
    """The real frame rate over a sliding window."""

    def __init__(self, window=2.0):
        self.window = window
        self.times = []

    def tick(self, now=None):
        """Count a frame at `now` (default: the monotonic clock)."""
        now = time.monotonic() if now is None else now
        self.times.append(now)
        while self.times and now - self.times[0] > self.window:
            self.times.pop(0)

    def rate(self):
        """Frames per second over the window; 0 before two frames."""
        if len(self.times) < 2:
            return 0.0
        return (len(self.times) - 1) / (self.times[-1] - self.times[0])
