"""The preview's PNG writer (animator.preview.png): lossless, a file every decoder reads."""
from __future__ import annotations

import io
import zlib

import numpy as np
import pytest
from PIL import Image

from animator.preview.png import encode_png


@pytest.mark.parametrize("shape", [(1, 1, 3), (3, 5, 3), (48, 64, 3), (57, 101, 3)])
def test_it_decodes_to_the_same_pixels(shape):
    image = np.random.default_rng(sum(shape)).integers(0, 256, shape, dtype=np.uint8)
    decoded = Image.open(io.BytesIO(encode_png(image)))
    assert decoded.format == "PNG" and decoded.mode == "RGB"
    assert decoded.size == (shape[1], shape[0])
    assert np.array_equal(np.asarray(decoded), image)


def test_it_is_signature_header_data_end_with_good_checksums():
    data = encode_png(np.full((2, 3, 3), 7, dtype=np.uint8))
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    kinds, at = [], 8
    while at < len(data):
        length = int.from_bytes(data[at:at + 4], "big")
        kind, body = data[at + 4:at + 8], data[at + 8:at + 8 + length]
        assert int.from_bytes(data[at + 8 + length:at + 12 + length], "big") == \
            zlib.crc32(kind + body)
        kinds.append(kind)
        at += 12 + length
    assert kinds == [b"IHDR", b"IDAT", b"IEND"]
    rows = zlib.decompress(data[8 + 12 + 13 + 8:-12 - 4])
    assert rows == (b"\x00" + b"\x07" * 9) * 2  # each row: no filter, then its bytes


def test_it_refuses_what_is_not_an_rgb_or_rgba_image():
    with pytest.raises(ValueError, match=r"\(H, W, 3\) or \(H, W, 4\) uint8"):
        encode_png(np.zeros((4, 4), dtype=np.uint8))
    with pytest.raises(ValueError):
        encode_png(np.zeros((4, 4, 3), dtype=np.float64))
    with pytest.raises(ValueError):
        encode_png(np.zeros((4, 4, 2), dtype=np.uint8))


@pytest.mark.parametrize("shape", [(1, 1, 4), (48, 64, 4), (57, 101, 4)])
def test_rgba_decodes_to_the_same_pixels_and_alpha(shape):
    """A transparent storyboard's frames are RGBA (straight alpha), as `still` writes
    them: they come out as RGBA PNGs, alpha kept."""
    image = np.random.default_rng(sum(shape)).integers(0, 256, shape, dtype=np.uint8)
    decoded = Image.open(io.BytesIO(encode_png(image)))
    assert decoded.mode == "RGBA" and decoded.size == (shape[1], shape[0])
    assert np.array_equal(np.asarray(decoded), image)


def test_a_transparent_storyboards_frame_is_served_with_its_alpha(tmp_path):
    import animator
    from animator.preview.project import Project
    from animator.preview.server import PreviewServer

    from builders import small_board

    path = tmp_path / "clear.yaml"
    path.write_text(small_board(output={"background": "transparent", "file": "c.webm"}))
    project = Project(path)
    project.load()
    server = PreviewServer(("127.0.0.1", 0), project)
    try:
        for params in ({"t": "0.5"}, {"t": "0.5", "width": "32"}):
            body, headers = server.render(params, "/api/frame")
            decoded = Image.open(io.BytesIO(body))
            assert decoded.mode == "RGBA" and headers["Animator-Size"] == \
                f"{decoded.size[0]}x{decoded.size[1]}"
            expected = animator.render_frame(project.timeline_for(project.good, decoded.size[0]),
                                             0.5)
            assert expected.shape[2] == 4
            assert np.array_equal(np.asarray(decoded), expected)
    finally:
        server.server_close()
