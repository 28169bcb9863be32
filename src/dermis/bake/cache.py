"""Content-addressed cache of bake results, so a bake is never redone for the same inputs.

Keys hash dermis' version, the bake's name, its parameters and the bytes of its inputs
(files or arrays); values are .npy files under ``$DERMIS_CACHE`` or
``$XDG_CACHE_HOME/dermis/bakes`` (``~/.cache/dermis/bakes``).
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path
from typing import Callable

import numpy as np

from ..version import __version__
from ..images import atomic_path


def cache_dir() -> Path:
    if os.environ.get("DERMIS_CACHE"):
        return Path(os.environ["DERMIS_CACHE"])
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return base / "dermis" / "bakes"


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
        digest.update(json.dumps(item, sort_keys=True, default=str).encode())


def cache_key(name: str, params: dict, inputs) -> str:
    digest = hashlib.sha256(f"dermis {__version__} {name}".encode())
    _feed(digest, params)
    _feed(digest, inputs)
    return digest.hexdigest()


def cached(name: str, params: dict, inputs, compute: Callable[[], np.ndarray]) -> tuple[np.ndarray, bool]:
    """``compute()``'s result, from the cache when the same bake ran before; returns (array, hit)."""
    path = cache_dir() / f"{name}-{cache_key(name, params, inputs)[:32]}.npy"
    if path.is_file():
        try:
            return np.load(path, allow_pickle=False), True
        except (OSError, ValueError):
            pass  # a damaged entry is recomputed and replaced
    result = compute()
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with atomic_path(path) as tmp:
            with open(tmp, "wb") as f:
                np.save(f, result, allow_pickle=False)
    except OSError:
        pass  # a read-only cache only costs time
    return result, False
