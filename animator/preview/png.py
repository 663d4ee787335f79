"""Frames as PNG, fast: the rows unfiltered, deflated by zlib at level 1.

The page asks for a frame on every pointer move, so encoding is on the path from a
scrub to the picture. Pillow's PNG encoder chooses a filter for every row, which here
costs 8-12 ms for a 640x360 frame (level 1); unfiltered rows deflated at level 1 take
about 1.5 ms and, for rendered frames (flat backgrounds, smooth shading), come out no
larger. PNG is lossless, so the decoded pixels are render_frame's exactly (a test
decodes them with Pillow). The file is the smallest the format allows: IHDR (8-bit
RGB, or RGBA for a transparent storyboard's frames, straight alpha as `animator still`
writes them; not interlaced), one IDAT, IEND; no color chunks, so browsers do not
convert.
"""
from __future__ import annotations

import struct
import zlib

import numpy as np

SIGNATURE = b"\x89PNG\r\n\x1a\n"
LEVEL = 1  # zlib's fastest level that still compresses


def _chunk(kind: bytes, data: bytes) -> bytes:
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))


#: PNG's color type for 3 channels (RGB) and 4 (RGBA, straight alpha).
COLOR_TYPES = {3: 2, 4: 6}


def encode_png(image: np.ndarray, level: int = LEVEL) -> bytes:
    """An (H, W, 3) or (H, W, 4) uint8 image (RGB, RGBA) as the bytes of a PNG file."""
    image = np.asarray(image)
    if image.ndim != 3 or image.shape[2] not in COLOR_TYPES or image.dtype != np.uint8:
        raise ValueError(f"encode_png takes an (H, W, 3) or (H, W, 4) uint8 image, not "
                         f"{image.dtype} {image.shape}")
    height, width, channels = image.shape
    rows = np.zeros((height, 1 + channels * width), dtype=np.uint8)  # 0 (no filter) first
    rows[:, 1:] = image.reshape(height, channels * width)
    header = struct.pack(">IIBBBBB", width, height, 8, COLOR_TYPES[channels], 0, 0, 0)
    return (SIGNATURE + _chunk(b"IHDR", header) +
            _chunk(b"IDAT", zlib.compress(rows.tobytes(), level)) + _chunk(b"IEND", b""))
