"""Names of storyboard entities, and "did you mean" suggestions for every misspelling."""
from __future__ import annotations

import difflib
import re
from typing import Iterable

from animator.properties import NAME_PATTERN, RESERVED

NAME_RE = re.compile(NAME_PATTERN)


def suggestion(word: str, options: Iterable[str]) -> str:
    """'; did you mean 'x'?' for the closest option, or '' when none is close."""
    options = [o for o in options if isinstance(o, str)]
    matches = difflib.get_close_matches(word, options, n=1, cutoff=0.6)
    if not matches:
        lowered = {o.lower(): o for o in options}
        if word.lower() in lowered:
            matches = [lowered[word.lower()]]
    return f"; did you mean '{matches[0]}'?" if matches else ""


def one_of(options: Iterable[str]) -> str:
    """'a, b or c' for messages."""
    options = [f"'{o}'" for o in options]
    if len(options) <= 1:
        return "".join(options)
    return ", ".join(options[:-1]) + " or " + options[-1]


def name_problem(name: str) -> str | None:
    """Why `name` is not a valid entity name, or None if it is."""
    if name in RESERVED:
        return (f"'{name}' is reserved and cannot name an object, light or material "
                f"(reserved: {', '.join(RESERVED)})")
    if not NAME_RE.match(name):
        return (f"'{name}' is not a valid name: use letters, digits, '_' and '-', "
                "starting with a letter")
    return None


def article(noun: str) -> str:
    """'an object', 'a light'."""
    return f"an {noun}" if noun[:1] in ("a", "e", "i", "o", "u") else f"a {noun}"
