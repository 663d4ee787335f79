"""animator.output.yuv: R'G'B' frames to yuv420p planes, BT.709 TV range, as the encoders read them."""
from __future__ import annotations

import imageio_ffmpeg
import numpy as np
import pytest
import subprocess

from animator.output.yuv import frame_bytes, plane_sizes, to_yuv420

KR, KB = 0.2126, 0.0722


def exact(frame: np.ndarray) -> np.ndarray:
    """The conversion in float64, rounded to the nearest code value: the reference."""
    rgb = frame.astype(np.float64) / 255.0
    h, w = frame.shape[:2]

    def ycc(c):
        y = KR * c[..., 0] + (1 - KR - KB) * c[..., 1] + KB * c[..., 2]
        return y, (c[..., 2] - y) / (2 * (1 - KB)), (c[..., 0] - y) / (2 * (1 - KR))

    y, _, _ = ycc(rgb)
    ch, cw = (h + 1) // 2, (w + 1) // 2
    mean = np.empty((ch, cw, 3))
    for j in range(ch):
        for i in range(cw):
            mean[j, i] = rgb[2 * j:2 * j + 2, 2 * i:2 * i + 2].reshape(-1, 3).mean(axis=0)
    _, cb, cr = ycc(mean)
    planes = (16 + 219 * y, 128 + 224 * cb, 128 + 224 * cr)
    return np.concatenate([np.floor(p + 0.5).astype(np.uint8).ravel() for p in planes])


@pytest.mark.parametrize("size", [(64, 48), (63, 47), (1, 1), (5, 2), (2, 5)])
def test_matches_the_exact_bt709_conversion(size):
    w, h = size
    rng = np.random.default_rng(w * 100 + h)
    frame = rng.integers(0, 256, (h, w, 3), dtype=np.uint8)
    got = to_yuv420(frame).astype(int)
    want = exact(frame).astype(int)
    assert got.shape == (frame_bytes(w, h),)
    # float32 arithmetic: off by one only where the exact value sits on a half level
    assert np.abs(got - want).max() <= 1
    assert (got != want).mean() < 0.01


def kernel_model(frame: np.ndarray) -> np.ndarray:
    """The kernel's own arithmetic in numpy, for a bit-exact comparison: Y' in fixed
    point with 16 fraction bits, chroma in float32 from each block's channel sums."""
    h, w = frame.shape[:2]
    c = frame.astype(np.int64)
    k = [round(65536 * 219.0 / 255.0 * x) for x in (KR, 1 - KR - KB, KB)]
    y = ((c[..., 0] * k[0] + c[..., 1] * k[1] + c[..., 2] * k[2] + 16 * 65536 + 32768)
         >> 16).astype(np.uint8)
    # blocks of 2 x 2; a last odd row pairs with itself, a last odd column stands alone
    rows = np.minimum(np.arange(0, h, 2)[:, None] + np.array([0, 1]), h - 1)  # (ch, 2)
    sums = c[rows[:, 0]] + c[rows[:, 1]]  # (ch, w, 3): the pair of rows
    pairs = sums[:, : w - w % 2].reshape(sums.shape[0], -1, 2, 3).sum(axis=2)
    count = np.full(pairs.shape[1], 4.0, np.float32)
    if w % 2:
        pairs = np.concatenate([pairs, sums[:, -1:]], axis=1)
        count = np.append(count, np.float32(2.0))
    mean = pairs.astype(np.float32) * (np.float32(1.0) / count)[None, :, None]
    luma = (np.float32(KR) * mean[..., 0] + np.float32(1 - KR - KB) * mean[..., 1]
            + np.float32(KB) * mean[..., 2])
    cu = np.float32(224.0 / 255.0 / (2.0 * (1.0 - KB)))
    cv = np.float32(224.0 / 255.0 / (2.0 * (1.0 - KR)))
    cb = (np.float32(128.5) + cu * (mean[..., 2] - luma)).astype(np.uint8)
    cr = (np.float32(128.5) + cv * (mean[..., 0] - luma)).astype(np.uint8)
    return np.concatenate([y.ravel(), cb.ravel(), cr.ravel()])


@pytest.mark.parametrize("size", [(64, 48), (64, 47), (63, 48), (63, 47), (1, 1), (1, 2),
                                  (2, 1), (1279, 3), (5, 2), (2, 5)])
def test_every_byte_is_the_kernels_arithmetic(size):
    # bit for bit (the float32 chroma rounds as written), at every parity of the sides:
    # the rows of a block, the last odd row and column, the planes' layout
    w, h = size
    rng = np.random.default_rng(7 * w + h)
    frame = rng.integers(0, 256, (h, w, 3), dtype=np.uint8)
    assert np.array_equal(to_yuv420(frame), kernel_model(frame))


def test_known_code_values():
    frame = np.zeros((2, 4, 3), np.uint8)
    frame[:, :2] = (255, 255, 255)  # white block
    frame[:, 2:] = (255, 0, 0)  # red block
    out = to_yuv420(frame)
    n, cw, ch = plane_sizes(4, 2)
    y, cb, cr = out[:n].reshape(2, 4), out[n:n + cw * ch], out[n + cw * ch:]
    assert (y[:, :2] == 235).all() and (y[:, 2:] == 63).all()  # 16 + 219 * 0.2126 = 62.6
    assert list(cb) == [128, 102] and list(cr) == [128, 240]  # 128 - 224 * 0.2126 / 1.8556


def test_black_and_white_span_the_tv_range():
    for value, (y, c) in ((0, (16, 128)), (255, (235, 128))):
        out = to_yuv420(np.full((4, 4, 3), value, np.uint8))
        assert (out[:16] == y).all() and (out[16:] == c).all()


def test_the_buffer_is_reused_when_it_fits():
    frame = np.zeros((4, 6, 3), np.uint8)
    out = to_yuv420(frame)
    assert to_yuv420(frame, out) is out
    assert to_yuv420(np.zeros((4, 8, 3), np.uint8), out) is not out


@pytest.mark.video
def test_ffmpeg_reads_the_planes_as_we_lay_them_out():
    # ffmpeg's own yuv420p -> rgb24 of our planes gives back the picture (odd size too)
    w, h = 33, 17
    frame = np.zeros((h, w, 3), np.uint8)
    frame[:, : w // 2] = (200, 40, 40)
    frame[:, w // 2:] = (40, 40, 200)
    result = subprocess.run(
        [imageio_ffmpeg.get_ffmpeg_exe(), "-loglevel", "error", "-f", "rawvideo",
         "-pix_fmt", "yuv420p", "-s", f"{w}x{h}", "-i", "-",
         "-vf", "scale=in_color_matrix=bt709:in_range=tv", "-f", "rawvideo",
         "-pix_fmt", "rgb24", "-"],
        input=to_yuv420(frame).tobytes(), capture_output=True, check=True)
    back = np.frombuffer(result.stdout, np.uint8).reshape(h, w, 3).astype(int)
    # away from the colour edge (chroma is shared by 2 x 2 blocks)
    assert np.abs(back[:, :12] - (200, 40, 40)).max() <= 3
    assert np.abs(back[:, 21:] - (40, 40, 200)).max() <= 3


def test_the_prepared_signature_is_the_one_frames_are_converted_with():
    """yuv.prepare compiles the conversion for one signature before the first frame: it
    must be the one to_yuv420 calls it with, or the first frame compiles it again."""
    from numba import typeof

    from animator.output import yuv

    frame = np.zeros((4, 6, 3), np.uint8)  # as the renderer hands frames on
    out = np.empty(frame_bytes(6, 4), np.uint8)
    assert (typeof(frame.reshape(-1)), typeof(4), typeof(6), typeof(out)) == yuv._SIGNATURE


#: In a fresh Python: open an MP4 writer, wait for the conversion it prepares, then
#: write a frame: print the conversion's compiled signatures before and after the frame.
_PREPARED = r"""
import sys, threading
import numpy as np
from animator.output import yuv
from animator.output.video import VideoWriter
before = len(yuv._convert.signatures)
with VideoWriter(sys.argv[1], size=(16, 8), fps=10, expected_frames=1) as writer:
    for thread in threading.enumerate():
        if thread.name == "yuv-compile":
            thread.join()
    ready = len(yuv._convert.signatures)
    writer.write(np.full((8, 16, 3), 128, np.uint8))
print(before, ready, len(yuv._convert.signatures))
"""


@pytest.mark.video
def test_a_video_writer_has_the_conversion_ready_before_its_first_frame(tmp_path):
    done = subprocess.run([__import__("sys").executable, "-c", _PREPARED,
                           str(tmp_path / "p.mp4")], capture_output=True, text=True,
                          timeout=600)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["0", "1", "1"]
    assert (tmp_path / "p.mp4").stat().st_size > 0


def test_prepare_leaves_a_plain_function_alone(monkeypatch):
    """Under NUMBA_DISABLE_JIT the conversion is a plain function: nothing to prepare,
    and a writer still opens."""
    from animator.output import yuv

    monkeypatch.setattr(yuv, "_convert", yuv._convert.py_func)
    monkeypatch.setattr(yuv, "_preparing", False)
    yuv.prepare()  # no AttributeError, no thread
    assert not yuv._preparing
