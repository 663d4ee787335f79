"""Files written whole or not at all: a temporary file beside the target, then renamed.

Every file animator writes (stills, sheets, curve plots, baked samples, the schema)
goes through `atomic_write`, so a failure or an interrupt never leaves a half-written
file, and an earlier file at the target stays as it was.
"""
from __future__ import annotations

import os
from pathlib import Path
from typing import Callable

import numpy as np

from animator.errors import ExternalFailure


def atomic_write(path: str | os.PathLike, write: Callable[[Path], None]) -> Path:
    """Call `write(temp)` for a temporary file beside `path`, then move it onto `path`.

    OSErrors (disk full, permissions) become one-line ExternalFailures; on any
    failure, Ctrl-C included, the temporary file is removed and `path` is untouched.
    """
    path = Path(path)
    temp = path.with_name(f".{path.name}.partial-{os.getpid()}{path.suffix}")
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
