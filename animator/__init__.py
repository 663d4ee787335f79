"""animator: keyframe animation and tweening with its own shaded z-buffer renderer.

A storyboard (YAML) flows one way: storyboard -> timeline -> frame state ->
renderer -> encoder. The top-level API is small:

    sb = animator.load("storyboards/lecture.yaml")   # a validated Storyboard
    tl = animator.timeline(sb)                       # tracks, sampling, frame states
    img = animator.render_frame(sb, 1.5)             # (H, W, 3) uint8 at t = 1.5 s
    animator.render_video(sb, "renders/lecture.mp4")
    animator.easing.get("in-out-cubic")(0.25)        # 0.0625
"""
from __future__ import annotations

from typing import Any

# Thread settings (numpy's BLAS held to one thread) must be in the environment before
# numpy is first imported; animator.runtime sets them and imports nothing heavy.
from animator import runtime as _runtime  # noqa: F401

from animator.version import __version__  # noqa: E402
__all__ = ["load", "timeline", "render_frame", "render_video", "easing", "__version__"]


def __getattr__(name: str) -> Any:
    # imported on first use, so `import animator.easing` stays light
    if name in ("load", "timeline", "render_frame", "render_video"):
        from animator import api

        return getattr(api, name)
    if name == "easing":
        import importlib

        return importlib.import_module("animator.easing")
    raise AttributeError(f"module 'animator' has no attribute '{name}'")
