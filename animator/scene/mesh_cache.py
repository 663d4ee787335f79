"""An on-disk cache of built meshes (plain numpy arrays), so a warm run neither
rebuilds a primitive nor splits its render mesh again, and never imports trimesh or
scipy for them.

An entry is one uncompressed `.npz` file named by the sha256 of its key: what was
built from what (a primitive's name and parameters, or a mesh's arrays and its crease
angle), the source of the modules that build it (so editing the code invalidates
every entry), and the numpy and trimesh versions. Entries are written to a temporary
file and moved into place (os.replace), so a reader never sees half an entry. A
folder that cannot be written is skipped silently; an entry that cannot be read (cut
short, corrupt: the zip's CRC is checked on reading, or not what its key says) is
built again and replaced. The folder is `$ANIMATOR_CACHE_DIR`, else
`$XDG_CACHE_HOME/animator`, else `~/.cache/animator`, with the meshes under
`meshes/`; it is kept under MAX_BYTES by removing the entries read least recently.
"""
from __future__ import annotations

import hashlib
import os
import tempfile
from pathlib import Path
from typing import Iterable

import numpy as np

__all__ = ["ArrayCache", "cache_folder", "MAX_BYTES"]

MAX_BYTES = 512 * 1024 * 1024  # the meshes folder is pruned to this after a write
_SUFFIX = ".npz"
_KEY = "__key__"  # the entry's full key, stored beside its arrays


def cache_folder() -> Path:
    """The folder of animator's caches (not created here)."""
    own = os.environ.get("ANIMATOR_CACHE_DIR")
    if own:
        return Path(own).expanduser()
    xdg = os.environ.get("XDG_CACHE_HOME")
    if xdg and Path(xdg).is_absolute():
        return Path(xdg) / "animator"
    return Path.home() / ".cache" / "animator"


def _trimesh_release() -> str:
    """The installed trimesh's dist-info name (its version), found without importing
    it (importing trimesh is what the cache saves)."""
    from importlib.util import find_spec

    try:
        spec = find_spec("trimesh")
        if spec is None or spec.origin is None:
            return "no trimesh"
        package = Path(spec.origin).parent
        found = sorted(p.name for p in package.parent.glob("trimesh-*.dist-info"))
        if found:
            return ",".join(found)
        return f"{package}:{(package / '__init__.py').stat().st_mtime_ns}"
    except (OSError, ValueError, ImportError):
        return "trimesh ?"


class ArrayCache:
    """Named arrays on disk, looked up by a key; `sources` are the files of the code
    whose output is cached (their bytes are part of every key)."""

    def __init__(self, kind: str, sources: Iterable[str | os.PathLike]):
        self.kind = kind
        self.sources = tuple(Path(s) for s in sources)
        self._code: str | None = None

    def code_key(self) -> str:
        if self._code is None:
            h = hashlib.sha256()
            for path in self.sources:
                h.update(path.name.encode())
                try:
                    h.update(path.read_bytes())
                except OSError:
                    h.update(b"?")
            h.update(np.__version__.encode())
            h.update(_trimesh_release().encode())
            self._code = h.hexdigest()
        return self._code

    def _full_key(self, key: str) -> str:
        return f"{self.kind}\n{self.code_key()}\n{key}"

    def path(self, key: str) -> Path:
        digest = hashlib.sha256(self._full_key(key).encode()).hexdigest()
        return cache_folder() / "meshes" / f"{self.kind}-{digest[:40]}{_SUFFIX}"

    def load(self, key: str) -> dict[str, np.ndarray] | None:
        """The arrays stored under `key`, or None (not there, or not readable)."""
        try:
            path = self.path(key)
            with np.load(path, allow_pickle=False) as entry:
                arrays = {name: entry[name] for name in entry.files}
        except Exception:  # missing, cut short, corrupt: built again
            return None
        stored = arrays.pop(_KEY, None)
        if stored is None or stored.dtype.kind != "U" or str(stored) != self._full_key(key):
            return None
        try:
            os.utime(path)  # read recently: pruned last
        except OSError:
            pass
        return arrays

    def store(self, key: str, arrays: dict[str, np.ndarray]) -> None:
        """Write the arrays under `key`; any failure leaves the cache as it was."""
        temp = None
        try:
            path = self.path(key)
            path.parent.mkdir(parents=True, exist_ok=True)
            fd, temp = tempfile.mkstemp(prefix=path.stem + ".", suffix=".tmp",
                                        dir=path.parent)
            with os.fdopen(fd, "wb") as f:
                np.savez(f, **{_KEY: np.array(self._full_key(key))}, **arrays)
            os.replace(temp, path)
            temp = None
            _prune(path.parent, MAX_BYTES)
        except Exception:  # a read-only or full disk, no home folder: no cache
            pass
        finally:
            if temp is not None:
                try:
                    os.unlink(temp)
                except OSError:
                    pass


def _prune(folder: Path, budget: int) -> None:
    """Remove the entries read least recently until the folder holds <= budget bytes."""
    import time

    for path in folder.glob("*.tmp"):  # left by a process that was killed mid-write
        try:
            if path.stat().st_mtime < time.time() - 3600:
                path.unlink()
        except OSError:
            pass
    entries = []
    for path in folder.glob("*" + _SUFFIX):
        try:
            st = path.stat()
        except OSError:
            continue
        entries.append((st.st_mtime_ns, st.st_size, path))
    total = sum(size for _, size, _ in entries)
    for _, size, path in sorted(entries):
        if total <= budget:
            break
        try:
            path.unlink()
            total -= size
        except OSError:
            pass
