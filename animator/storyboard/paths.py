"""Keeping every file a storyboard touches inside the storyboard's folder.

A mesh path must be relative and, after resolving symlinks, inside the folder; so must
everything a mesh file references: OBJ `mtllib` files and the texture maps inside
them, glTF `uri`s of buffers and images (`data:` URIs are fine). These checks read the
references themselves, before any loader sees the file. `output.file` must be
a plain relative path: no `..`, no `:` (a URL or a drive), no control characters (it is
written relative to the current directory).

Each check returns None when the path is fine, or a message saying what is wrong.
"""
from __future__ import annotations

import json
import os
import re
import stat
import struct
from pathlib import Path, PurePosixPath, PureWindowsPath
from typing import Collection
from urllib.parse import unquote, urlsplit

from animator.output.files import NAME_MAX, shortened

_MTL_MAPS = ("map_ka", "map_kd", "map_ks", "map_ke", "map_ns", "map_d", "map_bump",
             "bump", "disp", "decal", "refl", "norm", "map_pr", "map_pm", "map_ps",
             "map_aat")
# options of MTL texture statements and how many values each takes
_MTL_OPTIONS = {"-blendu": 1, "-blendv": 1, "-boost": 1, "-mm": 2, "-o": 3, "-s": 3,
                "-t": 3, "-texres": 1, "-clamp": 1, "-bm": 1, "-imfchan": 1, "-type": 1,
                "-cc": 1}
#: The longest path a file system opens, in bytes (Linux's PATH_MAX; a name between
#: slashes is at most NAME_MAX).
PATH_MAX = 4096


def is_absolute(text: str) -> bool:
    return (PurePosixPath(text).is_absolute() or PureWindowsPath(text).is_absolute()
            or bool(PureWindowsPath(text).drive) or text.startswith(("\\", "/", "~")))


def inside(path: Path, folder: Path) -> bool:
    """True if `path`, with symlinks resolved, is `folder` or under it."""
    try:
        resolved = path.resolve()
    except (OSError, RuntimeError):  # a symlink loop
        return False
    return resolved == folder or folder in resolved.parents


def length_problem(text: str, what: str) -> str | None:
    """Why no file system opens the path `text`, or None: a name in it (between slashes)
    of more than NAME_MAX bytes, or more than PATH_MAX bytes in all."""
    size = len(text.encode("utf-8", "surrogatepass"))
    if size > PATH_MAX:
        return (f"{what} '{shortened(text)}' is {size:,} bytes long; a path can be at most "
                f"{PATH_MAX:,}")
    for name in re.split(r"[\\/]", text):
        size = len(name.encode("utf-8", "surrogatepass"))
        if size > NAME_MAX:
            which = "is" if name == text else f"holds a name ('{shortened(name)}') that is"
            return (f"{what} '{shortened(text)}' {which} {size} bytes long; file names can be "
                    f"at most {NAME_MAX}")
    return None


def check_relative_inside(text: str, base: Path, folder: Path, what: str) -> str | None:
    """`text` (relative to `base`) must be relative, of a length the file system takes,
    and stay inside `folder`."""
    if "\x00" in text:
        return f"{what} '{text}' holds a NUL character"
    problem = length_problem(text, what)
    if problem:
        return problem
    if is_absolute(text):
        return (f"{what} '{text}' must be a relative path (relative to the storyboard's "
                "folder); absolute paths are not allowed")
    if not inside(base / text, folder):
        return f"{what} '{text}' is outside the storyboard's folder"
    return None


class NotRegularFile(OSError):
    """A FIFO, socket or device where a file was expected."""


def read_regular(path: Path, read: bool = True) -> bytes:
    """The bytes of `path` (b"" unless `read`) if it is a regular file (symlinks
    followed). It is opened without blocking and checked before anything is read, so a
    FIFO cannot hang the load; NotRegularFile if it is not a regular file, OSError if it
    cannot be read."""
    fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_BINARY", 0))
    try:
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            raise NotRegularFile(f"{path} is not a regular file")
        if not read:
            return b""
        chunks = []
        while chunk := os.read(fd, 1 << 20):
            chunks.append(chunk)
        return b"".join(chunks)
    finally:
        os.close(fd)


class FileProblem(Exception):
    """A file a storyboard names that cannot be used (the message says why)."""


def missing_problem(text: str, path: Path, what: str,
                    suffixes: Collection[str] | None = None) -> str | None:
    """Why the file `text` (at `path`) cannot be found, or None where it exists: it does
    not (with a "did you mean" among the files beside it, those with `suffixes` only
    when given), or a folder on the way cannot be searched."""
    try:
        exists = path.exists()
    except OSError as error:  # a folder on the way that cannot be searched
        return f"{what} '{text}' cannot be read: {error.strerror or error}"
    if exists:
        return None
    hint = ""
    if path.parent.is_dir():
        try:
            from animator.storyboard.names import suggestion

            names = [p.name for p in path.parent.iterdir()
                     if suffixes is None or p.suffix.lower() in suffixes]
            hint = suggestion(path.name, names)
        except OSError:
            hint = ""
    return f"{what} '{text}' does not exist (looked in {path.parent}){hint}"


def regular_inside(text: str, base: Path, folder: Path, what: str, *, read: bool = True
                   ) -> bytes:
    """The bytes of the file `text` (relative to `base`; b"" unless `read`), which must
    be relative, stay inside `folder`, exist and be a regular file; FileProblem naming
    what is wrong otherwise. The mesh files' rules, for textures and sound."""
    problem = check_relative_inside(text, base, folder, what)
    if problem:
        raise FileProblem(problem)
    path = base / text
    problem = missing_problem(text, path, what)
    if problem:
        raise FileProblem(problem)
    if path.is_dir():
        raise FileProblem(f"{what} '{text}' is a folder, not a file")
    try:
        return read_regular(path, read=read)
    except NotRegularFile:
        raise FileProblem(f"{what} '{text}' is not a regular file (a FIFO, socket or "
                          "device cannot be read as one)") from None
    except OSError as error:
        raise FileProblem(f"{what} '{text}' cannot be read: {error.strerror or error}") \
            from None


def check_output_file(text: str) -> str | None:
    """output.file must be a plain relative path: no drive, no URL (`file:...`,
    `tcp://...`: ffmpeg would read one as a protocol), no '..', no control characters."""
    if not text.strip():
        return "output.file must not be empty"
    if "\x00" in text:
        return "output.file holds a NUL character"
    if any(ord(c) < 32 or ord(c) == 127 for c in text):
        return (f"output.file {text!r} holds a control character (a newline or a tab); "
                "give a plain file name")
    if ":" in text and not is_absolute(text):
        return (f"output.file '{text}' holds ':', as a URL (file:, tcp://, ...) does; "
                "output.file is a plain path relative to the current directory, like "
                "renders/x.mp4")
    if is_absolute(text):
        return (f"output.file '{text}' must be a relative path (it is written relative "
                "to the current directory); absolute paths are not allowed")
    if ".." in re.split(r"[\\/]", text):
        return f"output.file '{text}' must not contain '..'"
    problem = length_problem(text, "output.file")
    if problem:
        return problem
    if text.endswith(("/", "\\")):
        return f"output.file '{text}' names a folder; give a file name like renders/x.mp4"
    return None


# ---------------------------------------------------------------- references in files

def obj_references(data: bytes) -> list[tuple[int, str]]:
    """(line number, file name) of every `mtllib` file of an OBJ file."""
    refs = []
    for number, line in enumerate(data.decode("utf-8", "replace").splitlines(), 1):
        parts = line.strip().split(None, 1)
        if len(parts) == 2 and parts[0] == "mtllib":
            # file names are separated by spaces; a name with spaces cannot be told apart
            refs.extend((number, name) for name in parts[1].split())
    return refs


def _map_file(args: list[str]) -> str | None:
    """The file name of an MTL map statement's arguments, after its options."""
    i = 0
    while i < len(args) and args[i].lower() in _MTL_OPTIONS:
        i += 1 + _MTL_OPTIONS[args[i].lower()]
    return " ".join(args[i:]) if i < len(args) else None


def mtl_references(data: bytes) -> list[tuple[int, str]]:
    """(line number, file name) of every texture map of an MTL file."""
    refs = []
    for number, line in enumerate(data.decode("utf-8", "replace").splitlines(), 1):
        words = line.strip().split()
        if not words or words[0].lower() not in _MTL_MAPS:
            continue
        name = _map_file(words[1:])
        if name is not None:
            refs.append((number, name))
    return refs


def mtl_diffuse_maps(data: bytes) -> dict[str, tuple[int, str]]:
    """Material name -> (line number, file name) of its `map_Kd`, in the MTL's order."""
    maps: dict[str, tuple[int, str]] = {}
    material = None
    for number, line in enumerate(data.decode("utf-8", "replace").splitlines(), 1):
        words = line.split("#", 1)[0].strip().split()
        if not words:
            continue
        if words[0].lower() == "newmtl":
            material = " ".join(words[1:])
        elif words[0].lower() == "map_kd" and material is not None:
            name = _map_file(words[1:])
            if name is not None:
                maps.setdefault(material, (number, name))
    return maps


def gltf_json(data: bytes, binary: bool) -> dict:
    """The JSON of a .gltf file or of a .glb file's JSON chunk; ValueError if malformed."""
    if binary:
        if len(data) < 20 or data[:4] != b"glTF":
            raise ValueError("not a GLB file (no 'glTF' header)")
        chunk_length, chunk_type = struct.unpack_from("<II", data, 12)
        if chunk_type != 0x4E4F534A or 20 + chunk_length > len(data):
            raise ValueError("the GLB file's first chunk is not its JSON")
        text = data[20:20 + chunk_length]
    else:
        text = data
    try:
        result = json.loads(text.decode("utf-8-sig"))
    except (UnicodeDecodeError, json.JSONDecodeError) as error:
        raise ValueError(f"its JSON is malformed: {error}") from None
    if not isinstance(result, dict):
        raise ValueError("its JSON is not an object")
    return result


def gltf_references(document: dict) -> list[str]:
    """Every `uri` in a glTF document (buffers, images, and any extension's)."""
    uris: list[str] = []

    def walk(value, depth=0):
        if depth > 64:
            return
        if isinstance(value, dict):
            for key, item in value.items():
                if key == "uri":
                    uris.append(item if isinstance(item, str) else repr(item))
                else:
                    walk(item, depth + 1)
        elif isinstance(value, list):
            for item in value:
                walk(item, depth + 1)

    walk(document)
    return uris


def check_uri(uri: str, base: Path, folder: Path) -> str | None:
    """A glTF uri must be a data: URI or a relative path inside the folder."""
    if uri.startswith("data:"):
        return None
    parts = urlsplit(uri)
    if parts.scheme and len(parts.scheme) > 1:  # 'c:' is a drive, not a scheme
        return f"uri '{uri}' is not a relative file path (remote and {parts.scheme}: " \
               "URIs are not allowed)"
    return check_relative_inside(unquote(uri), base, folder, "uri")
