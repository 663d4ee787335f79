"""`--watch`: do it again whenever the storyboard (or a mesh file it uses) changes.

The files are polled (their modification time, size and inode; no new dependency),
every `interval` seconds. A change is acted on once the files have stayed the same for
one poll, so an editor's save in several writes is read once, whole. A bad storyboard
prints its one-line error and the watch goes on; Ctrl-C ends it (exit 130).

    watch(path, action, max_cycles=None)

`action()` does the work and returns (a line to print, the files it read); the
storyboard is always watched. `max_cycles` bounds the number of polls, for tests.
"""
from __future__ import annotations

import os
import sys
import time
import traceback
import warnings
from pathlib import Path
from typing import Callable, Iterable, TextIO

from animator.errors import AnimatorError, StoryboardError, StoryboardWarning

INTERVAL = 0.3  # seconds between polls

Signature = tuple


def signature(paths: Iterable[Path]) -> Signature:
    """What changes when a file is saved: (mtime_ns, size, inode) per path, or None."""
    result = []
    for path in paths:
        try:
            st = os.stat(path)
            result.append((str(path), st.st_mtime_ns, st.st_size, st.st_ino))
        except OSError:
            result.append((str(path), None))
    return tuple(result)


def storyboard_files(sb) -> list[Path]:
    """The storyboard's file and the files it loaded (relative to its folder): mesh
    files and what they reference (MTL files, textures), morph targets, texture files,
    the sound."""
    folder = Path(sb.path).parent
    files = [Path(sb.path)]
    for obj in sb.objects.values():
        if getattr(obj.mesh, "digest", ""):
            files.append(folder / obj.mesh.source)
            files.extend(folder / ref for ref in getattr(obj.mesh, "references", ()))
    for material in sb.materials.values():
        texture = getattr(material, "texture", None)
        if texture is not None:
            files.append(folder / texture.image.source)
    audio = getattr(sb.output, "audio", None)
    if audio is not None:
        files.append(Path(audio.path))
    files.extend(Path(f) for f in getattr(sb, "files", ()))
    return list(dict.fromkeys(files))


def _stamp() -> str:
    return time.strftime("%H:%M:%S")


def watch(path: str | os.PathLike, action: Callable[[], tuple[str, list[Path]]], *,
          interval: float = INTERVAL, max_cycles: int | None = None,
          out: TextIO | None = None, sleep: Callable[[float], None] | None = None) -> int:
    """Run `action` now and after every change, until Ctrl-C (or `max_cycles` polls).

    Returns how many times the action ran. Errors the author can fix (a bad storyboard,
    a failed encode) are printed as one line and the watch goes on; so is the traceback
    of a bug, so a session is not lost to it.
    """
    out = sys.stderr if out is None else out
    sleep = time.sleep if sleep is None else sleep
    storyboard = Path(path)
    files: list[Path] = [storyboard]
    done: Signature | None = None  # the files as they were when the action last ran
    previous: Signature | None = None  # the files at the previous poll
    runs = 0
    cycle = 0
    print(f"watching {storyboard} for changes (Ctrl-C to stop)", file=out, flush=True)
    while max_cycles is None or cycle < max_cycles:
        cycle += 1
        now = signature(files)
        if now != done and (done is None or now == previous):
            runs += 1
            before = list(files)
            started = time.monotonic()
            try:
                with warnings.catch_warnings():
                    # every pass shows its warnings again, not only the first
                    warnings.simplefilter("always", StoryboardWarning)
                    line, read = action()
                files = [storyboard] + [Path(p) for p in read if Path(p) != storyboard]
                print(f"{_stamp()} {line} ({time.monotonic() - started:.2f} s)", file=out,
                      flush=True)
            except AnimatorError as error:
                shown = error if isinstance(error, StoryboardError) else f"animator: {error}"
                print(f"{_stamp()} {shown}", file=out, flush=True)
                print("  (still watching: fix it and save)", file=out, flush=True)
            except OSError as error:
                print(f"{_stamp()} animator: {error.strerror or error}", file=out, flush=True)
            except Exception:  # a bug in animator: show it, keep watching
                traceback.print_exc(file=out)
                print("animator: internal error (a bug in animator; please report it with "
                      "the traceback above); still watching", file=out, flush=True)
            # the files as they were before this pass: a save during it is seen next poll
            # (when the action read other files, those are taken as they are now)
            done = now if files == before else signature(files)
            now = done
        previous = now
        if max_cycles is not None and cycle >= max_cycles:
            break
        sleep(interval)
    return runs
