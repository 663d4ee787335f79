"""The storyboard the preview shows: as last loaded, and what went wrong since.

A save that loads replaces the storyboard (a new generation); a save that does not
keeps the last good one, so the page goes on showing its pictures, and records the
errors to show over them. The timelines at the sizes the page asks for (`width=`) are
compiled once per generation and size, from a copy of the storyboard whose
`output.size` is that size (as the sheet's panels are), so a smaller frame is exactly
`render_frame` of that copy.
"""
from __future__ import annotations

import os
import sys
import threading
import traceback
from collections import OrderedDict
from dataclasses import dataclass
from pathlib import Path

from animator.api import load, timeline
from animator.errors import AnimatorError, StoryboardError
from animator.sheet import panel_storyboard
from animator.storyboard.model import Storyboard
from animator.tweening.track import Timeline
from animator.watch import storyboard_files

#: Timelines kept for sizes other than the output's (a size control, thumbnails).
SIZES_KEPT = 8


@dataclass(frozen=True)
class Loaded:
    """One successful load of the storyboard."""

    storyboard: Storyboard
    timeline: Timeline
    generation: int  # 1 for the first load, one more for every later good save
    files: tuple[Path, ...]  # the storyboard and the files it read (watch.storyboard_files)


def error_data(error: BaseException, path: str | os.PathLike) -> dict:
    """An error as the API reports it: {file, line, column, message, text}, where
    text is the one line the command line prints (FILE:LINE:COL: message)."""
    if isinstance(error, StoryboardError):
        loc = error.location
        return {"file": loc.file if loc else str(path), "line": loc.line if loc else None,
                "column": loc.col if loc else None, "message": error.message,
                "text": str(error) if loc else f"{path}: {error.message}"}
    if isinstance(error, OSError):
        message = f"cannot read it: {error.strerror or error}"
    elif isinstance(error, AnimatorError):
        message = str(error)
    else:
        message = f"internal error (a bug in animator; the traceback is in the terminal): {error}"
    return {"file": str(path), "line": None, "column": None, "message": message,
            "text": f"{path}: {message}"}


def height_for(size: tuple[int, int], width: int) -> int:
    """The height of a frame `width` pixels wide with the storyboard's aspect."""
    return max(1, round(width * size[1] / size[0]))


class Project:
    """The previewed storyboard: the last good load and the current errors."""

    def __init__(self, path: str | os.PathLike):
        self.path = str(path)
        self._lock = threading.Lock()
        self._good: Loaded | None = None
        self._errors: tuple[dict, ...] = ()
        self._sizes: OrderedDict[tuple[int, int], Timeline] = OrderedDict()

    def load(self) -> Loaded:
        """Load the storyboard (raises StoryboardError as `animator still` would)."""
        sb = load(self.path)
        tl = timeline(sb)
        with self._lock:
            generation = self._good.generation + 1 if self._good else 1
            self._good = Loaded(sb, tl, generation, tuple(storyboard_files(sb)))
            self._errors = ()
            return self._good

    def reload(self) -> bool:
        """Load again after a save: True when it loaded, else the errors are kept
        (and the last good storyboard stays)."""
        try:
            self.load()
            return True
        except Exception as error:  # the page shows whatever went wrong
            if not isinstance(error, (AnimatorError, OSError)):
                traceback.print_exc(file=sys.stderr)
            with self._lock:
                self._errors = (error_data(error, self.path),)
            return False

    @property
    def good(self) -> Loaded:
        """The last storyboard that loaded."""
        with self._lock:
            assert self._good is not None, "load() first"
            return self._good

    @property
    def errors(self) -> tuple[dict, ...]:
        """What is wrong with the file as it is now (empty when it loads)."""
        with self._lock:
            return self._errors

    def files(self) -> list[Path]:
        """The files to watch: the storyboard, and the files its last good load read."""
        with self._lock:
            files = list(self._good.files) if self._good else []
        return files or [Path(self.path)]

    def timeline_for(self, loaded: Loaded, width: int) -> Timeline:
        """The timeline whose frames are `width` pixels wide."""
        size = tuple(loaded.storyboard.output.size)
        if width == size[0]:
            return loaded.timeline
        key = (loaded.generation, width)
        with self._lock:
            found = self._sizes.get(key)
            if found is not None:
                self._sizes.move_to_end(key)
                return found
        smaller = timeline(panel_storyboard(loaded.storyboard, (width, height_for(size, width))))
        with self._lock:
            self._sizes[key] = smaller
            while len(self._sizes) > SIZES_KEPT:
                self._sizes.popitem(last=False)
        return smaller
