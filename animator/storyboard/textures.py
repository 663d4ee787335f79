"""Texture images: PNG or JPEG files (and images inside glTF files), read safely.

A texture file follows the mesh files' rules: a relative path that stays inside the
storyboard's folder (symlinks resolved), a regular file (a FIFO or a device is refused
before it is opened for reading, so nothing blocks), and here also: PNG or JPEG by its
own bytes, whatever its name says, at most MAX_TEXELS texels. Every problem is a
TextureFileError with a message that names the file; the caller adds where the file
was named (the storyboard's line, and the MTL or glTF line when a mesh file brought
it in).

What is kept is the image as written: (H, W, 3) uint8 sRGB, row 0 at the top; the
texture's own alpha is dropped (the contract ignores it), a grey or palette image
becomes RGB. Linearising and the mip pyramid are the timeline's (scene/texture.py).
"""
from __future__ import annotations

import contextlib
import hashlib
import io
import threading
import warnings
from pathlib import Path

import numpy as np

from animator.storyboard import paths
from animator.storyboard.model import TextureImage

#: The largest texture, in texels (16384 x 16384): Pillow's decompression-bomb limit
#: is far lower by default, and a texture that size is 1 GiB of float32 levels.
MAX_TEXELS = 16384 * 16384
#: The formats a texture may have, by the first bytes of the file.
SIGNATURES = {"PNG": b"\x89PNG\r\n\x1a\n", "JPEG": b"\xff\xd8\xff"}
#: Held while Pillow's own limit is set to MAX_TEXELS (see _our_limit).
_LIMIT_LOCK = threading.Lock()


class TextureFileError(Exception):
    """A texture that cannot be used (the message names it; no location yet)."""


def image_format(data: bytes) -> str | None:
    """'PNG' or 'JPEG' by the file's signature, else None."""
    for name, signature in SIGNATURES.items():
        if data.startswith(signature):
            return name
    return None


def _what_it_is(data: bytes) -> str:
    known = {b"GIF8": "a GIF", b"RIFF": "a RIFF file (WebP?)", b"BM": "a BMP",
             b"II*\x00": "a TIFF", b"MM\x00*": "a TIFF", b"<": "text (SVG or HTML?)"}
    for signature, name in known.items():
        if data.startswith(signature):
            return name
    return "not an image animator reads" if data else "empty"


def _too_large(name: str, size: str) -> TextureFileError:
    return TextureFileError(f"texture '{name}' is {size}; at most {MAX_TEXELS:,} texels "
                            "(16384x16384) are allowed")


@contextlib.contextmanager
def _our_limit():
    """While opening: MAX_TEXELS decides, not Pillow's lower decompression-bomb limit
    (its warning, unlocated, is silenced; its error kept only past twice MAX_TEXELS,
    where decode names it in our words). Pillow's setting is put back after."""
    from PIL import Image

    with _LIMIT_LOCK, warnings.catch_warnings():
        warnings.simplefilter("ignore", Image.DecompressionBombWarning)
        before = Image.MAX_IMAGE_PIXELS
        Image.MAX_IMAGE_PIXELS = MAX_TEXELS
        try:
            yield
        finally:
            Image.MAX_IMAGE_PIXELS = before


def decode(data: bytes, name: str) -> np.ndarray:
    """The (H, W, 3) uint8 RGB pixels of a PNG or JPEG; TextureFileError otherwise."""
    from PIL import Image, UnidentifiedImageError

    kind = image_format(data)
    if kind is None:
        raise TextureFileError(f"texture '{name}' is {_what_it_is(data[:8])}; a texture "
                               "must be PNG or JPEG")
    try:
        with _our_limit():
            opened = Image.open(io.BytesIO(data), formats=[kind])
        with opened as image:
            width, height = image.size
            if width * height > MAX_TEXELS:
                raise _too_large(name, f"{width}x{height}")
            image.load()
            pixels = _rgb(image)
    except TextureFileError:
        raise
    except Image.DecompressionBombError:  # past twice MAX_TEXELS: not even opened
        raise _too_large(name, f"over {2 * MAX_TEXELS:,} texels") from None
    except UnidentifiedImageError:  # its message names the BytesIO, at its address
        raise TextureFileError(f"texture '{name}' could not be read as {kind}: it is "
                               "truncated or damaged past its first bytes") from None
    except Exception as error:  # Pillow on a truncated or malformed file
        raise TextureFileError(f"texture '{name}' could not be read as {kind}: "
                               f"{type(error).__name__}: {error}") from None
    pixels = np.ascontiguousarray(pixels)
    if pixels.ndim != 3 or pixels.shape[2] != 3 or pixels.size == 0:
        raise TextureFileError(f"texture '{name}' has no pixels")
    pixels.setflags(write=False)
    return pixels


def _rgb(image) -> np.ndarray:
    """Any PNG or JPEG mode as (H, W, 3) uint8: grey repeated, a palette looked up,
    16 bits a channel kept to their high byte, alpha dropped."""
    if image.mode in ("I;16", "I;16B", "I;16L", "I"):
        grey = np.asarray(image, dtype=np.uint32) >> 8
        return np.repeat(np.clip(grey, 0, 255).astype(np.uint8)[:, :, None], 3, axis=2)
    if image.mode == "P":
        image = image.convert("RGBA")  # a palette with transparency: as Pillow advises
    return np.asarray(image.convert("RGB"), dtype=np.uint8)


def image(data: bytes, name: str, source: str, wrap: str = "repeat") -> TextureImage:
    """A TextureImage from an encoded image's bytes."""
    return TextureImage(pixels=decode(data, name), source=source,
                        digest=hashlib.sha256(data).hexdigest(), wrap=wrap)


def read_file(text: str, base: Path, folder: Path, what: str = "texture") -> bytes:
    """The bytes of the file `text` (relative to `base`), which must stay inside
    `folder` and be a regular file; TextureFileError naming what is wrong."""
    try:
        return paths.regular_inside(text, base, folder, what)
    except paths.FileProblem as problem:
        raise TextureFileError(str(problem)) from None


def load(text: str, folder: Path, base: Path | None = None) -> TextureImage:
    """The texture file `text`, relative to `base` (default: the storyboard's folder
    `folder`), inside `folder`."""
    folder = folder.resolve()
    base = folder if base is None else base
    data = read_file(text, base, folder)
    source = (base / text).resolve().relative_to(folder).as_posix()
    return image(data, text, source)
