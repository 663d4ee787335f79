"""The options of one property's track, as a storyboard's `tracks:` mapping writes them.

Kept apart from the sampling code (track.py) so the storyboard's model can name them
without loading the timeline.
"""
from __future__ import annotations

from dataclasses import field
from typing import Any

from animator import properties

#: The options of one property's track (an entity's `tracks:` mapping in a storyboard:
#: curve, pace, ease, loop, clamp, tension, continuity, bias, as animator.properties
#: lists them), and `location`, where they are written.
TrackOptions = properties.record(
    "TrackOptions", "track", __name__, "The options of one property's track.",
    last=(("location", Any, field(default=None)),))
