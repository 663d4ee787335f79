"""Checking ease specs where they are written (animator.easing knows the set)."""
from __future__ import annotations

import warnings

from animator.storyboard.units import fail
from animator.storyboard.yaml_source import Node, Scalar, kind_name


def check_spec(spec: str) -> str | None:
    """None if animator.easing accepts `spec`, else its message."""
    from animator.tweening import easing  # imported late: the loader need not load it

    try:
        with warnings.catch_warnings():
            # a spring's "not settled" warning depends on the segment's real
            # duration, which the timeline knows; it warns there
            warnings.simplefilter("ignore")
            easing.get(spec)
    except ValueError as error:
        return str(error)
    return None


def ease(node: Node, what: str) -> str:
    """The ease spec written at `node` (stripped), checked with animator.easing.get."""
    if not isinstance(node, Scalar) or node.kind != "str":
        raise fail(node, f"{what} must be an ease such as 'linear', 'in-out-cubic' or "
                         f"'cubic-bezier(0.25, 0.1, 0.25, 1)', got {kind_name(node)}")
    spec = node.text.strip()
    problem = check_spec(spec)
    if problem:
        raise fail(node, f"{what}: {problem}")
    return spec
