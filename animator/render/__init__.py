"""The renderer: FrameState -> (H, W, 3) uint8 image ((H, W, 4), straight alpha from
coverage, when the frame is transparent). It knows nothing of YAML or time.

    render(state)          the image
    render_buffers(state)  the image with the (supersampled) depth and visibility buffers
    render_linear(state)   the frame in linear light, before dither and 8-bit rounding
    encode_linear(frame, encoding, tone, dither, count)
                           such a frame (or the sum of count of them) as render encodes it

One frame (frame.draw), stage by stage, each a numba kernel (see the modules):
  pipeline.gather      objects -> world positions, normals, clip coordinates, screen
                       positions (raster.project_vertex), faces, edges
  shadows.prepare      only with a light with shadows: each such light's depth maps,
                       drawn from the light by the same setup, clipping, binning and
                       coverage (raster.depth_strip), and the tables the shading looks
                       them up in (visibility.py)
  shading.*_colors     Gouraud vertex colors, flat face colors (only where used; split
                       into each shadowed light's share on a shadow receiver)
  raster.setup/clip    reject, clip (near plane + guard band), cull, set up (depth and
                       shading planes), bin to row strips
  lines.*              wireframe / hidden-line edges: clip, project, bin to row strips
  strips.draw_strips   per row strip, on the thread that owns it: depth + triangle-id
                       visibility buffer (top-left rule), lines (depth-tested), shade
                       the visible pixels (shading.shade_row, perspective-correct),
                       average the antialias blocks, encode (output: linear / sRGB), tone
camera.py holds the view and projection matrices.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from animator import runtime

runtime.choose()  # the threading layer, before any kernel runs

from animator.render.frame import draw  # noqa: E402
from animator.render.pipeline import Workspace, workspace

if TYPE_CHECKING:
    from animator.scene.state import FrameState

__all__ = ["render", "render_buffers", "render_linear", "encode_linear", "RenderBuffers"]


@dataclass(frozen=True)
class RenderBuffers:
    """A rendered frame and, at the supersampled size, what the raster saw."""

    image: np.ndarray  # (H, W, 3) uint8
    depth: np.ndarray  # (N H, N W) float64 z_ndc, 1.0 where nothing was drawn
    ids: np.ndarray  # (N H, N W) int32: raster triangle, -1 background, <= -2 a line
    face_of: np.ndarray  # (R,) int64: the frame-wide source face of each raster triangle
    object_faces: tuple[tuple[int, int], ...]  # per object: its range of source faces
    # the raster triangles as the rasterizer got them (rows with flag SKIP are unset)
    raster_x: np.ndarray  # (R, 3) int64 fixed-point screen x (raster.SUBPIXEL per pixel)
    raster_y: np.ndarray  # (R, 3) int64 fixed-point screen y
    raster_flag: np.ndarray  # (R,) int8 raster.SKIP / FRONT / BACK


def render(state: FrameState) -> np.ndarray:
    """Render one frame: an (H, W, 3) uint8 C-contiguous image, H, W = size[1], size[0]
    ((H, W, 4) RGBA with straight alpha when state.transparent).

    Safe to call from several threads at once (each has its own buffers; see
    animator.runtime for the threading layer)."""
    with runtime.kernel_lock():
        return draw(state, workspace()).image


def render_linear(state: FrameState, into: np.ndarray | None = None,
                  add: bool = False) -> np.ndarray:
    """The frame as `render` has it before encoding: (H, W, 3) float64 linear values in
    the working space, before the encoding, tone, dither and 8-bit rounding; (H, W, 4)
    when state.transparent: the colors premultiplied by alpha, then the alpha (the
    coverage, 0 to 1). `into`: such an array to write the frame to (`add`: to add it
    to, as motion blur sums its sub-frames) instead of a new one; it is returned.
    encode_linear(render_linear(state), ...) is render(state), byte for byte."""
    height, width = int(state.size[1]), int(state.size[0])
    if into is None:
        into = np.empty((height, width, 4 if state.transparent else 3), np.float64)
        add = False
    with runtime.kernel_lock():
        draw(state, workspace(), linear=into, add=add)
    return into


def encode_linear(frame: np.ndarray, encoding: str, tone: str, dither: bool,
                  count: int = 1) -> np.ndarray:
    """The 8-bit image of `frame` / count (frame: a render_linear frame, or the sum of
    count of them), encoded as `render` encodes (render.encoding, render.tone and
    render.dither, as in the FrameState; the same per-value encoders and dither
    pattern); with 4 channels, straight alpha: the colors are divided by the alpha."""
    from animator.render.encode import DITHER, ENCODED_LEVELS, SRGB_CELL_LEVEL, SRGB_CELL_THRESHOLD
    from animator.render.strips import encode_frame

    frame = np.ascontiguousarray(frame, dtype=np.float64)
    out = np.empty(frame.shape, np.uint8)
    with runtime.kernel_lock():
        encode_frame(frame, float(count), encoding == "srgb", tone == "printer",
                     SRGB_CELL_LEVEL, SRGB_CELL_THRESHOLD, bool(dither), ENCODED_LEVELS,
                     DITHER, out)
    return out


def render_buffers(state: FrameState) -> RenderBuffers:
    """Render one frame and keep copies of its buffers (for tests and debugging)."""
    with runtime.kernel_lock():
        d = draw(state, Workspace(), export=True)
    t = d.tri
    face_of = np.arange(t.ntri, dtype=np.int64)
    face_of[t.nface:] = t.tsrc[t.nface:t.ntri]
    return RenderBuffers(
        image=d.image, depth=d.depth, ids=d.ids, face_of=face_of,
        object_faces=tuple((span[3], span[4]) for span in d.geo.spans),
        raster_x=t.tX[: t.ntri].astype(np.int64), raster_y=t.tY[: t.ntri].astype(np.int64),
        raster_flag=t.tflag[: t.ntri].copy(),
    )
