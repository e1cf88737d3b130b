"""decode_image: sensor_msgs/Image fields -> BGR uint8, without ROS."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from borfeo_ros.scoring.image_codec import DEFAULT_MAX_PIXELS, ImageDecodeError, decode_image


def _bgr(h=3, w=5, seed=0):
    return np.random.RandomState(seed).randint(0, 256, (h, w, 3)).astype(np.uint8)


def _pad_rows(rows, pad):
    """Append ``pad`` junk bytes to each row (a step larger than the row)."""
    h = rows.shape[0]
    flat = rows.reshape(h, -1)
    junk = np.full((h, pad), 0xAB, np.uint8)
    return np.concatenate([flat, junk], axis=1)


@pytest.mark.parametrize("pad", [0, 3])
def test_bgr8_rgb8_bgra8_rgba8_roundtrip(pad):
    img = _bgr()
    h, w = img.shape[:2]
    alpha = np.full((h, w, 1), 77, np.uint8)
    cases = {
        "bgr8": img,
        "rgb8": img[:, :, ::-1],
        "bgra8": np.concatenate([img, alpha], axis=2),
        "rgba8": np.concatenate([img[:, :, ::-1], alpha], axis=2),
    }
    for enc, raw in cases.items():
        rows = _pad_rows(raw, pad)
        out = decode_image(enc, h, w, rows.shape[1], rows.tobytes())
        assert out.dtype == np.uint8 and out.shape == (h, w, 3), enc
        np.testing.assert_array_equal(out, img, err_msg=enc)


def test_mono8_and_aliases():
    g = np.arange(15, dtype=np.uint8).reshape(3, 5)
    out = decode_image("mono8", 3, 5, 5, g.tobytes())
    np.testing.assert_array_equal(out, np.repeat(g[:, :, None], 3, axis=2))
    np.testing.assert_array_equal(decode_image("8UC1", 3, 5, 5, g.tobytes()), out)
    img = _bgr()
    np.testing.assert_array_equal(decode_image("8UC3", 3, 5, 15, img.tobytes()), img)


@pytest.mark.parametrize("big", [0, 1])
def test_mono16_scaled_full_range(big):
    v = np.array([[0, 257, 65535], [32768, 1000, 128]], dtype=np.uint16)
    raw = v.astype(">u2" if big else "<u2").tobytes()
    out = decode_image("mono16", 2, 3, 6, raw, is_bigendian=big)
    expected = np.round(v.astype(np.float64) * 255 / 65535).astype(np.uint8)
    np.testing.assert_array_equal(out[:, :, 0], expected)
    assert (out[:, :, 0] == out[:, :, 2]).all()
    assert out[0, 2, 0] == 255 and out[0, 0, 0] == 0 and out[0, 1, 0] == 1


def test_data_types_accepted():
    img = _bgr()
    raw = img.tobytes()
    for data in (raw, bytearray(raw), memoryview(raw), np.frombuffer(raw, np.uint8), list(raw), tuple(raw)):
        np.testing.assert_array_equal(decode_image("bgr8", 3, 5, 15, data), img)


def test_result_is_writable_copy():
    raw = _bgr().tobytes()
    out = decode_image("bgr8", 3, 5, 15, raw)
    assert out.flags.writeable and out.flags.c_contiguous
    out[:] = 0  # must not touch (immutable) raw
    assert raw == _bgr().tobytes()


@pytest.mark.parametrize("kwargs, needle", [
    (dict(encoding="yuv422"), "unsupported image encoding 'yuv422'"),
    (dict(encoding=None), "encoding must be a string"),
    (dict(height=0), "zero size"),
    (dict(width=0), "zero size"),
    (dict(step=14), "step 14 is smaller than width*bytes_per_pixel"),
    (dict(data=b"\0" * 44), "data has 44 bytes but step*height = 15*3 = 45"),
    (dict(data=b"\0" * 46), "data has 46 bytes"),
    (dict(height=-1), "height must be >= 0"),
    (dict(width=2.5), "width must be an integer"),
    (dict(data=[0] * 44 + [256]), "0..255"),
    (dict(data="abc"), "data must be bytes"),
    (dict(data=np.zeros(45, np.float32)), "must be uint8"),
    (dict(is_bigendian="yes"), "is_bigendian"),
])
def test_errors_are_clear(kwargs, needle):
    args = dict(encoding="bgr8", height=3, width=5, step=15, data=b"\0" * 45)
    args.update(kwargs)
    with pytest.raises(ImageDecodeError) as e:
        decode_image(**args)
    assert needle in str(e.value)


def test_unknown_encoding_lists_supported():
    with pytest.raises(ImageDecodeError) as e:
        decode_image("bayer_rggb8", 2, 2, 2, b"\0" * 4)
    assert "bgr8" in str(e.value) and "mono16" in str(e.value)


def test_enormous_image_rejected_before_reading_data():
    with pytest.raises(ImageDecodeError, match="more than the limit"):
        decode_image("mono8", 4097, 4096, 4096, b"")
    assert DEFAULT_MAX_PIXELS == 4096 * 4096
    with pytest.raises(ImageDecodeError, match="more than the limit"):
        decode_image("mono8", 10, 10, 10, b"\0" * 100, max_pixels=99)


ENCODINGS = st.sampled_from(["bgr8", "rgb8", "mono8", "bgra8", "rgba8", "mono16", "8UC3", "16UC1",
                             "BGR8", "", "yuv422", "bgr16", "32FC1", "\x00", "mono8 "])
SMALL = st.integers(min_value=-3, max_value=40)
ANY_INT = st.one_of(SMALL, st.integers(min_value=-(2 ** 70), max_value=2 ** 70))


@settings(max_examples=400, deadline=None)
@given(encoding=st.one_of(ENCODINGS, st.text(max_size=8), st.binary(max_size=8), st.none(), st.integers()),
       height=st.one_of(ANY_INT, st.floats(allow_nan=True), st.none(), st.booleans()),
       width=st.one_of(ANY_INT, st.floats(allow_nan=True), st.none()),
       step=st.one_of(ANY_INT, st.none()),
       data=st.one_of(st.binary(max_size=600), st.lists(st.integers(-300, 300), max_size=100), st.none(),
                      st.text(max_size=20), st.integers()),
       big=st.one_of(st.integers(-2, 3), st.booleans(), st.none(), st.text(max_size=2)))
def test_fuzz_only_image_decode_error(encoding, height, width, step, data, big):
    try:
        out = decode_image(encoding, height, width, step, data, is_bigendian=big)
    except ImageDecodeError:
        return
    assert out.dtype == np.uint8 and out.ndim == 3 and out.shape == (height, width, 3)


@settings(max_examples=200, deadline=None)
@given(enc=st.sampled_from(["bgr8", "rgb8", "mono8", "bgra8", "rgba8", "mono16"]),
       h=st.integers(1, 12), w=st.integers(1, 12), pad=st.integers(0, 9), seed=st.integers(0, 2 ** 16),
       trim=st.integers(-2, 2))
def test_fuzz_consistent_geometry(enc, h, w, pad, seed, trim):
    """Well-formed messages decode to HxWx3; any step/length mismatch is an ImageDecodeError."""
    bpp = {"bgr8": 3, "rgb8": 3, "mono8": 1, "bgra8": 4, "rgba8": 4, "mono16": 2}[enc]
    step = w * bpp + pad
    data = np.random.RandomState(seed).randint(0, 256, max(0, h * step + trim)).astype(np.uint8).tobytes()
    if trim != 0:
        with pytest.raises(ImageDecodeError):
            decode_image(enc, h, w, step, data)
    else:
        assert decode_image(enc, h, w, step, data).shape == (h, w, 3)
