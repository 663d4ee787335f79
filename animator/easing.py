"""`animator.easing`, as the storyboard contract names it: the eases of
animator.tweening.easing under their public name (`animator.easing.get(...)`).

This module is that module itself (not a copy of its names), so monkeypatching or
introspecting either name sees the same functions.
"""
import sys

from animator.tweening import easing as _easing

sys.modules[__name__] = _easing
