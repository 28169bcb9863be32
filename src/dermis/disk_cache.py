"""Content-addressed cache on disk: what is slow to make and always the same for the same inputs (the
skin's tables, the default head, the default environment, bakes) is made once and read back after.

Keys hash the name, the parameters, the bytes of the inputs (files or arrays), dermis' version and the
digest of dermis' own source, so an edit to the code that makes an entry never reads a stale one.
Entries are ``.npy`` / ``.npz`` files under ``$DERMIS_CACHE``, else the user's cache folder
(platformdirs: ``~/.cache/dermis`` on Linux). A cache that cannot be written or holds a damaged entry
only costs time: the entry is made again, never a failure.
"""

from __future__ import annotations

import hashlib
import json
import os
import zipfile
from functools import lru_cache
from pathlib import Path
from typing import Callable

import numpy as np

from .version import __version__


def cache_dir() -> Path:
    if os.environ.get("DERMIS_CACHE"):
        return Path(os.environ["DERMIS_CACHE"])
    import platformdirs

    return platformdirs.user_cache_path("dermis")


@lru_cache(maxsize=1)
def source_digest() -> str:
    """The digest of dermis' Python source (about 10 ms): part of every key."""
    digest = hashlib.sha256()
    package = Path(__file__).parent
    for path in sorted(package.rglob("*.py")):
        digest.update(path.relative_to(package).as_posix().encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


def _feed(digest, item) -> None:
    if isinstance(item, np.ndarray):
        digest.update(str((item.dtype, item.shape)).encode())
        digest.update(np.ascontiguousarray(item).tobytes())
    elif isinstance(item, (str, os.PathLike)) and Path(item).is_file():
        with open(item, "rb") as f:
            for block in iter(lambda: f.read(1 << 20), b""):
                digest.update(block)
    elif isinstance(item, (list, tuple)):
        for sub in item:
            _feed(digest, sub)
    else:
        digest.update(json.dumps(item, sort_keys=True, default=repr).encode())


def cache_key(name: str, params, inputs=()) -> str:
    digest = hashlib.sha256(f"dermis {__version__} {source_digest()} {name}".encode())
    _feed(digest, params)
    _feed(digest, inputs)
    return digest.hexdigest()


def entry_path(name: str, params, inputs=(), suffix: str = ".npy") -> Path:
    return cache_dir() / f"{name}-{cache_key(name, params, inputs)[:32]}{suffix}"


def _store(path: Path, write: Callable[[Path], None]) -> None:
    from .images import atomic_path
    from .errors import DermisError

    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with atomic_path(path) as tmp:
            write(tmp)
    except (OSError, DermisError):
        pass  # a read-only cache only costs time


def cached(name: str, params, inputs, compute: Callable[[], np.ndarray]) -> tuple[np.ndarray, bool]:
    """``compute()``'s array, from the cache when made before for the same inputs; returns (array, hit)."""
    path = entry_path(name, params, inputs)
    if path.is_file():
        try:
            return np.load(path, allow_pickle=False), True
        except (OSError, ValueError, EOFError):
            pass  # a damaged entry is made again and replaced
    result = np.asarray(compute())

    def write(tmp: Path) -> None:
        with open(tmp, "wb") as f:
            np.save(f, result, allow_pickle=False)

    _store(path, write)
    return result, False


def cached_arrays(name: str, params, inputs, compute: Callable[[], dict[str, np.ndarray]]) -> dict[str, np.ndarray]:
    """``compute()``'s named arrays (an ``.npz``), from the cache when made before for the same inputs."""
    path = entry_path(name, params, inputs, ".npz")
    if path.is_file():
        try:
            with np.load(path, allow_pickle=False) as stored:
                return {key: stored[key] for key in stored.files}
        except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile):
            pass  # a damaged entry is made again and replaced
    result = {key: np.asarray(value) for key, value in compute().items()}

    def write(tmp: Path) -> None:
        with open(tmp, "wb") as f:
            np.savez(f, **result)

    _store(path, write)
    return result
