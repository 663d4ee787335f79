"""The options of one property's track, as a storyboard's `tracks:` mapping writes them.

Kept apart from the sampling code (track.py) so the storyboard's model can name them
without loading the timeline.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from animator import properties

#: The options of one property's track (an entity's `tracks:` mapping in a storyboard:
#: curve, pace, ease, loop, clamp, tension, continuity, bias, as animator.properties
#: lists them), and `location`, where they are written.
TrackOptions = properties.record(
    "TrackOptions", "track", __name__, "The options of one property's track.",
    last=(("location", Any, field(default=None)),))


@dataclass(frozen=True)
class NoiseOptions:
    """A track's `noise:` (camera shake, wobble): `amplitude` (one number, or one per
    channel) times smooth noise in [-1, 1] (animator.tweening.noise) at `frequency`
    lattice points per second, `octaves` of it (each twice as fast and half as
    strong), the same for the same `seed`."""

    amplitude: tuple[float, ...]
    frequency: float = 1.0
    seed: int = 0
    octaves: int = 1
