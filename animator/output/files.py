"""Files written whole or not at all: a temporary file beside the target, then renamed.

Every file animator writes (stills, sheets, curve plots, baked samples, the schema)
goes through `atomic_write`, so a failure or an interrupt never leaves a half-written
file, and an earlier file at the target stays as it was.
"""
from __future__ import annotations

import hashlib
import os
from pathlib import Path
from typing import Callable

import numpy as np

from animator.errors import ExternalFailure


#: The longest file name (in bytes) on the file systems animator writes to.
NAME_MAX = 255


def sibling(path: Path, prefix: str, suffix: str) -> Path:
    """The file beside `path` named prefix + its name + suffix (a temporary file, a work
    folder), the name shortened, with a hash of it kept, where the whole would be longer
    than NAME_MAX bytes: an output name that fits is never refused for its helpers'."""
    whole = f"{prefix}{path.name}{suffix}"
    if len(whole.encode()) <= NAME_MAX:
        return path.with_name(whole)
    digest = hashlib.sha256(path.name.encode()).hexdigest()[:12]
    room = NAME_MAX - len(prefix.encode()) - len(suffix.encode()) - len(digest) - 1
    short = path.name.encode()[:max(room, 0)].decode("utf-8", "ignore")
    return path.with_name(f"{prefix}{short}~{digest}{suffix}")


def shortened(text: str) -> str:
    """`text` as an error shows a name or path that may be very long: its first 37
    characters and '...' past 40."""
    return text if len(text) <= 40 else text[:37] + "..."


def name_problem(path: str | os.PathLike, also: str = "") -> str | None:
    """Why `path`'s file name cannot be written (longer than NAME_MAX bytes), or None;
    `also`: a suffix animator adds for a file beside it (`.frames.sha256`)."""
    name = Path(path).name
    size = len((name + also).encode())
    if size <= NAME_MAX:
        return None
    added = f" with '{also}'" if also else ""
    return (f"the file name '{shortened(name)}'{added} is {size} bytes long; file names "
            f"can be at most {NAME_MAX}")


def atomic_write(path: str | os.PathLike, write: Callable[[Path], None]) -> Path:
    """Call `write(temp)` for a temporary file beside `path`, then move it onto `path`.

    OSErrors (disk full, permissions) become one-line ExternalFailures; on any
    failure, Ctrl-C included, the temporary file is removed and `path` is untouched.
    """
    path = Path(path)
    temp = sibling(path, ".", f".partial-{os.getpid()}{path.suffix}")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        write(temp)
        os.replace(temp, path)
    except OSError as e:
        temp.unlink(missing_ok=True)
        raise ExternalFailure(f"could not write {path}: {e.strerror or e}") from None
    except BaseException:
        temp.unlink(missing_ok=True)
        raise
    return path


def write_png(image: np.ndarray, path: str | os.PathLike) -> Path:
    """Write an (H, W, 3) uint8 image as PNG, or an (H, W, 4) one as RGBA (straight
    alpha); the target appears only when complete."""
    from PIL import Image

    path = Path(path)
    if path.suffix.lower() != ".png":
        raise ValueError(f"a still is written as PNG; '{path}' does not end in .png")
    image = np.ascontiguousarray(image, dtype=np.uint8)
    pixels = Image.fromarray(image, "RGBA" if image.ndim == 3 and image.shape[2] == 4
                             else "RGB")
    return atomic_write(path, lambda temp: pixels.save(temp, "PNG"))


def ffmpeg_path(path: str | os.PathLike[str]) -> str:
    """A file as ffmpeg is told it: ``file:`` and the absolute path, so that no name
    (``tcp://...``, ``pipe:1``, ``concat:a|b``) is ever read as another protocol."""
    return "file:" + os.path.abspath(os.fspath(path))
