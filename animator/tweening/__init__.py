"""Tweening: how values move between keys.

  easing    named eases (Penner, CSS, springs): progress in a segment -> eased progress
  curves    the paths through the keys: one small class per mode (linear, smooth, ...)
  track     Track and Timeline: sampling a compiled storyboard at any time
  compile   Storyboard -> Timeline (with the per-storyboard cache behind
            animator.timeline)
"""
