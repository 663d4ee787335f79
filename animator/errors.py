"""The errors animator reports to people, each with the exit code the CLI uses.

A StoryboardError is the author's to fix (exit 2); an ExternalFailure is the
environment's (ffmpeg failed, the disk is full: exit 3). Anything else that escapes
is a bug in animator (exit 1).
"""
from __future__ import annotations

import re
from dataclasses import dataclass

#: What would break a message's line: control characters, DEL, NEL and Unicode's line
#: and paragraph separators.
_BREAKS = re.compile("[\x00-\x1f\x7f\x85\u2028\u2029]")


def one_line(text: str) -> str:
    """`text` with control characters and line breaks written as escapes ('\\n',
    '\\x00'), so that a message stays one line whatever a storyboard's strings hold."""
    return _BREAKS.sub(lambda m: repr(m.group())[1:-1], text)


@dataclass(frozen=True)
class Location:
    """A place in a storyboard file; line and col are 1-based, as editors count."""

    file: str
    line: int
    col: int

    def __str__(self) -> str:
        return f"{self.file}:{self.line}:{self.col}"


class AnimatorError(Exception):
    """Base of the errors shown to people as one line, without a traceback."""

    exit_code = 1


class StoryboardError(AnimatorError):
    """Something in a storyboard is wrong; the message says what would be right."""

    exit_code = 2

    def __init__(self, message: str, location: Location | None = None):
        self.message = message = one_line(message)
        self.location = location
        super().__init__(one_line(f"{location}: {message}") if location else message)


class ExternalFailure(AnimatorError):
    """The environment failed us: ffmpeg, the disk, the file system."""

    exit_code = 3


class StoryboardWarning(UserWarning):
    """Legal but probably not what the author meant; printed, never fatal."""


class UsageError(AnimatorError):
    """The command line asks for something impossible (exit 2, like a bad storyboard)."""

    exit_code = 2
