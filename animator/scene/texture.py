"""Textures as the renderer samples them: texels in working space and their mip pyramid.

`build_texture(pixels, encoding, filter, wrap)` is called once per texture when a
storyboard is compiled (tweening/compile.py), never per frame: the image's 8-bit sRGB
texels are decoded to the renderer's working space (linear light under
`encoding: srgb`, v / 255 under `linear`), then the pyramid is built in that space.

The pyramid: level 0 is the image; level k + 1 has floor(w_k / 2) x floor(h_k / 2)
texels (at least 1 each way; OpenGL's sizes), down to 1 x 1. Each texel of level
k + 1 is the mean of the 2 x 2 texels of level k it covers (a box filter). Where a size
is odd, the n texels of a row are resampled to floor(n / 2) by exact area: each new
texel covers n / floor(n / 2) old ones (2 + 1/floor(n/2): the middle two whole, the
neighbours on either side in part), so no row or column is dropped and the mean of
every level is the mean of the image. An axis already 1 texel long stays 1.

A Texture is plain data (it pickles to workers with the Timeline); its levels are
read-only float32 arrays.
"""
from __future__ import annotations

from dataclasses import dataclass

from typing import TYPE_CHECKING

import numpy as np

from animator import properties

if TYPE_CHECKING:
    from scipy.sparse import csr_matrix


@dataclass(frozen=True, eq=False)
class Texture:
    """One texture, ready to sample.

    levels  the mip pyramid: level k is a (H_k, W_k, 3) float32 C-contiguous read-only
            array in working space; row 0 is the image's top row, so the texel at UV
            (u, v) (OpenGL's: (0, 0) the bottom-left) is at column u W_k - 1/2, row
            (1 - v) H_k - 1/2 (texel centers at half-integers); levels[0] is the image
    filter  nearest | bilinear | trilinear (animator.properties.TEXTURE_FILTERS)
    wrap    repeat | clamp | mirror (animator.properties.TEXTURE_WRAPS), the same for u
            and v
    source  what it was loaded from, for messages
    """

    levels: tuple[np.ndarray, ...]
    filter: str = "trilinear"
    wrap: str = "repeat"
    source: str = ""

    @property
    def size(self) -> tuple[int, int]:
        """(width, height) of level 0."""
        return (int(self.levels[0].shape[1]), int(self.levels[0].shape[0]))


def decode_texels(pixels: np.ndarray, encoding: str) -> np.ndarray:
    """8-bit sRGB texels -> float32 working space (linear light under srgb), through
    a table of the 256 levels (each computed in float64)."""
    levels = np.arange(256, dtype=np.float64) / 255.0
    if encoding == "srgb":
        levels = np.where(levels <= 0.04045, levels / 12.92,
                          np.power((levels + 0.055) / 1.055, 2.4))
    return levels.astype(np.float32)[np.asarray(pixels, dtype=np.uint8)]


def _halving(n: int) -> csr_matrix:
    """The (floor(n / 2), n) area-resampling matrix of one axis (rows sum to 1)."""
    from scipy.sparse import csr_matrix  # here: a storyboard without textures skips it

    m = max(1, n // 2)
    if n == 1:
        return csr_matrix(np.ones((1, 1)))
    width = n / m  # source texels per new texel
    rows, cols, weights = [], [], []
    for i in range(m):
        lo, hi = i * width, (i + 1) * width
        for j in range(int(np.floor(lo)), int(np.ceil(hi))):
            overlap = min(hi, j + 1) - max(lo, j)
            if overlap > 1e-12:
                rows.append(i)
                cols.append(j)
                weights.append(overlap / width)
    return csr_matrix((weights, (rows, cols)), shape=(m, n))


def next_level(level: np.ndarray) -> np.ndarray:
    """The next mip level of an (H, W, C) array: the 2 x 2 box filter (exact area
    resampling where a size is odd), in float64."""
    h, w, c = level.shape
    if h % 2 == 0 and w % 2 == 0:
        return level.reshape(h // 2, 2, w // 2, 2, c).mean(axis=(1, 3), dtype=np.float64)
    level = np.asarray(level, dtype=np.float64)
    rows = _halving(h) @ level.reshape(h, w * c)  # (h', w c)
    out = (_halving(w) @ rows.reshape(-1, w, c).transpose(1, 0, 2).reshape(w, -1))
    return np.asarray(out).reshape(-1, rows.shape[0], c).transpose(1, 0, 2)


def mip_levels(texels: np.ndarray) -> tuple[np.ndarray, ...]:
    """The pyramid of (H, W, C) texels, level 0 first, as read-only float32 arrays."""
    levels = []
    level = np.asarray(texels)
    while True:
        out = np.ascontiguousarray(level, dtype=np.float32)
        out.setflags(write=False)
        levels.append(out)
        if level.shape[0] == 1 and level.shape[1] == 1:
            return tuple(levels)
        level = next_level(out)


def build_texture(pixels: np.ndarray, encoding: str, filter: str = "trilinear",
                  wrap: str = "repeat", source: str = "") -> Texture:
    """A Texture from (H, W, 3) uint8 sRGB pixels (row 0 the top)."""
    if filter not in properties.TEXTURE_FILTERS:
        raise ValueError(f"filter must be one of {', '.join(properties.TEXTURE_FILTERS)}, "
                         f"not {filter!r}")
    if wrap not in properties.TEXTURE_WRAPS:
        raise ValueError(f"wrap must be one of {', '.join(properties.TEXTURE_WRAPS)}, "
                         f"not {wrap!r}")
    return Texture(levels=mip_levels(decode_texels(pixels, encoding)), filter=filter,
                   wrap=wrap, source=source)
