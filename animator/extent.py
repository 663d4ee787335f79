"""The numbers the renderer will use stay finite: every object, once its scale, rotation,
parents and morphs are applied, within properties.MAX_WORLD of the origin.

The loader bounds every number a storyboard writes (coordinates, lengths, scales,
times: animator.properties), but scales multiply down a chain of parents, morph
weights multiply their targets' offsets, and eases and curves overshoot their keys, so
what a frame draws is checked too: on frames spread over the video and at every key
frame, through `Timeline.at`, the frame states the renderer draws. The renderer itself
never crashes on what gets past (it draws nothing of a face or a line whose
coordinates are not finite); this check is what gives the author the line to fix.
"""
from __future__ import annotations

from fractions import Fraction

import numpy as np

from animator.errors import StoryboardError
from animator.properties import MAX_WORLD
from animator.storyboard.model import Storyboard
from animator.storyboard.units import limit_text
from animator.tweening.track import Timeline

#: Frames checked, spread evenly over the video (the key frames' times besides).
SAMPLES = 32


def _times(sb: Storyboard, tl: Timeline) -> list[Fraction]:
    count = tl.frame_count
    frames = {round(i * (count - 1) / (SAMPLES - 1)) for i in range(SAMPLES)} \
        if count > SAMPLES else set(range(count))
    times = {tl.frame_time(i) for i in frames}
    end = tl.frame_time(count - 1)
    times.update(kf.time for kf in sb.keyframes if kf.time <= end)
    return sorted(times)


def _corners(vertices: np.ndarray) -> np.ndarray:
    """The 8 corners of the vertices' bounding box: an affine map of them bounds the map
    of every vertex."""
    v = np.asarray(vertices, dtype=np.float64)
    with np.errstate(invalid="ignore"):
        low, high = v.min(axis=0), v.max(axis=0)
    pick = np.array([[(k >> a) & 1 for a in range(3)] for k in range(8)], dtype=bool)
    return np.where(pick, high, low)


def check_extent(sb: Storyboard, tl: Timeline) -> None:
    """StoryboardError at the object's definition if any object reaches beyond
    MAX_WORLD (or to a number that is not finite) at a checked frame."""
    boxes: dict[int, tuple[np.ndarray, np.ndarray]] = {}
    for t in _times(sb, tl):
        state = tl.at(t)
        for obj in state.objects:
            if len(obj.vertices) == 0:
                continue
            known = boxes.get(id(obj.vertices))
            if known is None or known[0] is not obj.vertices:
                known = boxes[id(obj.vertices)] = (obj.vertices, _corners(obj.vertices))
            m = np.asarray(obj.world, dtype=np.float64)
            with np.errstate(over="ignore", invalid="ignore"):
                world = known[1] @ m[:3, :3].T + m[:3, 3]
                reach = float(np.abs(world).max())
            if not reach <= MAX_WORLD:  # NaN too
                frame = t * tl.fps
                when = f"{float(t):g} s" + (f" (frame {frame})" if frame.denominator == 1
                                            else "")
                far = f"{limit_text(float(f'{reach:.3g}'))} units from the origin" \
                    if np.isfinite(reach) else "coordinates that are not finite numbers"
                raise StoryboardError(
                    f"object '{obj.name}' reaches {far} at {when}; the limit is "
                    f"{limit_text(MAX_WORLD)} (its scale, its parents' scales and its morphs "
                    "multiply its mesh): make it smaller", sb.where(f"objects.{obj.name}"))
