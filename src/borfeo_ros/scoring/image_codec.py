"""Decode the fields of a sensor_msgs/Image into a BGR uint8 array, without ROS or cv_bridge.

Supported encodings: bgr8, rgb8, mono8, bgra8, rgba8, mono16 (and the
aliases 8UC1 = mono8, 8UC3 = bgr8, 8UC4 = bgra8, 16UC1 = mono16, as
cv_bridge reads them). mono16 is scaled from the full 16-bit range to 8 bits
(v * 255 / 65535, rounded) so that frames of one camera stay comparable
(no per-frame min/max stretch). Alpha is dropped.

Any malformed input raises ImageDecodeError (a ValueError) and nothing else.
"""

import operator

import numpy as np

DEFAULT_MAX_PIXELS = 4096 * 4096

_ALIASES = {"8uc1": "mono8", "8uc3": "bgr8", "8uc4": "bgra8", "16uc1": "mono16"}


class ImageDecodeError(ValueError):
    """The image message's fields do not describe a decodable image."""


def _bgr(rows, h, w, bigendian):
    return rows.reshape(h, w, 3)


def _rgb(rows, h, w, bigendian):
    return rows.reshape(h, w, 3)[:, :, ::-1]


def _bgra(rows, h, w, bigendian):
    return rows.reshape(h, w, 4)[:, :, :3]


def _rgba(rows, h, w, bigendian):
    return rows.reshape(h, w, 4)[:, :, 2::-1]


def _mono8(rows, h, w, bigendian):
    g = rows.reshape(h, w)
    return np.repeat(g[:, :, None], 3, axis=2)


def _mono16(rows, h, w, bigendian):
    dt = np.dtype(">u2" if bigendian else "<u2")
    v = np.ascontiguousarray(rows).view(dt).reshape(h, w).astype(np.uint32)
    g = ((v * 255 + 32767) // 65535).astype(np.uint8)
    return np.repeat(g[:, :, None], 3, axis=2)


# encoding -> (bytes per pixel, converter from (H, W*bpp) uint8 rows to HxWx3 BGR)
_ENCODINGS = {
    "bgr8": (3, _bgr),
    "rgb8": (3, _rgb),
    "bgra8": (4, _bgra),
    "rgba8": (4, _rgba),
    "mono8": (1, _mono8),
    "mono16": (2, _mono16),
}

SUPPORTED_ENCODINGS = tuple(sorted(_ENCODINGS)) + tuple(sorted(k.upper() for k in _ALIASES))


def _int_field(name, value):
    if isinstance(value, bool):
        raise ImageDecodeError("%s must be an integer, got %r" % (name, value))
    try:
        v = operator.index(value)
    except TypeError:
        raise ImageDecodeError("%s must be an integer, got %r" % (name, type(value).__name__)) from None
    if v < 0:
        raise ImageDecodeError("%s must be >= 0, got %d" % (name, v))
    return v


def _as_uint8(data):
    """The message's data field as a flat uint8 array (no copy where possible)."""
    try:
        if isinstance(data, (bytes, bytearray)):
            return np.frombuffer(data, dtype=np.uint8)
        if isinstance(data, memoryview):
            return np.frombuffer(data.tobytes() if not data.c_contiguous else data.cast("B"), dtype=np.uint8)
        if isinstance(data, np.ndarray):
            if data.dtype != np.uint8:
                raise ImageDecodeError("data array must be uint8, got %s" % data.dtype)
            return data.reshape(-1)
        if isinstance(data, (list, tuple)):
            if len(data) == 0:
                return np.zeros(0, dtype=np.uint8)
            arr = np.asarray(data)
            if arr.ndim != 1 or arr.dtype.kind not in "iub":
                raise ImageDecodeError("data must be a flat sequence of byte values")
            if arr.size and (arr.min() < 0 or arr.max() > 255):
                raise ImageDecodeError("data values must be within 0..255")
            return arr.astype(np.uint8)
    except ImageDecodeError:
        raise
    except (TypeError, ValueError, OverflowError, BufferError) as exc:
        raise ImageDecodeError("unreadable data field: %s" % exc) from None
    raise ImageDecodeError("data must be bytes, bytearray, memoryview, a uint8 array or a list of ints; got %s"
                           % type(data).__name__)


def decode_image(encoding, height, width, step, data, is_bigendian=0, max_pixels=DEFAULT_MAX_PIXELS):
    """sensor_msgs/Image fields -> new HxWx3 BGR uint8 array (C-contiguous, owned by the caller)."""
    if isinstance(encoding, bytes):
        try:
            encoding = encoding.decode("ascii")
        except UnicodeDecodeError:
            raise ImageDecodeError("encoding is not ASCII text: %r" % (encoding,)) from None
    if not isinstance(encoding, str):
        raise ImageDecodeError("encoding must be a string, got %s" % type(encoding).__name__)
    key = encoding.strip().lower()
    key = _ALIASES.get(key, key)
    if key not in _ENCODINGS:
        raise ImageDecodeError("unsupported image encoding %r; supported: %s"
                               % (encoding, ", ".join(SUPPORTED_ENCODINGS)))
    bpp, convert = _ENCODINGS[key]
    h = _int_field("height", height)
    w = _int_field("width", width)
    step = _int_field("step", step)
    if isinstance(is_bigendian, bool):
        bigendian = is_bigendian
    else:
        try:
            bigendian = operator.index(is_bigendian) != 0
        except TypeError:
            raise ImageDecodeError("is_bigendian must be 0 or 1, got %r" % (is_bigendian,)) from None
    if h == 0 or w == 0:
        raise ImageDecodeError("image has zero size (%dx%d)" % (w, h))
    if max_pixels is not None and h * w > max_pixels:
        raise ImageDecodeError("image %dx%d has %d pixels, more than the limit of %d"
                               % (w, h, h * w, max_pixels))
    row_bytes = w * bpp
    if step < row_bytes:
        raise ImageDecodeError("step %d is smaller than width*bytes_per_pixel = %d*%d = %d for %s"
                               % (step, w, bpp, row_bytes, key))
    buf = _as_uint8(data)
    expected = step * h
    if buf.size != expected:
        raise ImageDecodeError("data has %d bytes but step*height = %d*%d = %d" % (buf.size, step, h, expected))
    rows = buf.reshape(h, step)[:, :row_bytes]
    out = convert(rows, h, w, bigendian)
    if not (out.flags.c_contiguous and out.flags.writeable and out.flags.owndata):
        out = np.array(out, dtype=np.uint8, order="C", copy=True)
    return out
