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


def test_it_refuses_what_is_not_an_rgb_image():
    with pytest.raises(ValueError, match=r"\(H, W, 3\) uint8"):
        encode_png(np.zeros((4, 4), dtype=np.uint8))
    with pytest.raises(ValueError):
        encode_png(np.zeros((4, 4, 3), dtype=np.float64))
