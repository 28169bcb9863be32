"""Paths a user gives: checked once, where they enter, with one clear line for each way they go wrong.

pathlib raises for names the file system refuses (a component over 255 bytes, a loop of links, a
folder that is a file) where a user expects "not found"; a scene file can be a FIFO that never ends or a
link to /dev/zero that never stops. Every reader of a user's file goes through here first.

``confine``: a render service or the batch renderer runs scene files it did not write; a scene file
naming ``/etc/passwd`` or ``../../secret.png`` must not read it. With a confining folder, every file a
scene names must resolve (links followed) inside it.
"""

from __future__ import annotations

import errno
import os
import stat
from pathlib import Path

from .errors import DermisError

NAME_MAX = 255  # bytes in one path component, on every file system dermis runs on


def _stat(path: Path, what: str) -> os.stat_result | None:
    """``os.stat`` (links followed); None where nothing is there; DermisError for a name that cannot exist."""
    for part in path.parts:
        if len(os.fsencode(part)) > NAME_MAX:
            raise DermisError(f"{_short(path)}: a name in this path is longer than {NAME_MAX} bytes; "
                              f"give the {what} a shorter name")
    try:
        return os.stat(path)
    except FileNotFoundError:
        return None
    except NotADirectoryError:
        raise DermisError(f"{_short(path)}: a folder in this path is a file; check the {what}'s path") from None
    except OSError as exc:
        if exc.errno in (errno.ENOENT, errno.ENOTDIR):
            return None
        if exc.errno == errno.ELOOP:
            raise DermisError(f"{_short(path)}: the links in this path form a loop; check the {what}'s path") from None
        raise DermisError(f"{_short(path)}: cannot look at the {what} ({exc.strerror})") from None


def _short(path) -> str:
    text = str(path)
    return text if len(text) <= 160 else text[:80] + "…" + text[-60:]


def input_file(path, what: str = "file") -> Path:
    """``path`` as a readable regular file (a link to one is fine), or one line saying why not."""
    path = Path(path)
    st = _stat(path, what)
    if st is None:
        raise DermisError(f"{_short(path)}: {what} not found")
    if stat.S_ISDIR(st.st_mode):
        raise DermisError(f"{_short(path)}: is a folder; give the {what} itself")
    if not stat.S_ISREG(st.st_mode):
        raise DermisError(f"{_short(path)}: not a regular file (a device, pipe or socket); give the {what} as a file")
    return path


def input_dir(path, what: str = "folder") -> Path:
    path = Path(path)
    st = _stat(path, what)
    if st is None:
        raise DermisError(f"{_short(path)}: {what} not found")
    if not stat.S_ISDIR(st.st_mode):
        raise DermisError(f"{_short(path)}: not a folder; give the {what}")
    return path


def kind_of(path, what: str = "file") -> str:
    """``"file"``, ``"dir"``, ``"missing"`` or ``"other"`` (a device, pipe or socket)."""
    st = _stat(Path(path), what)
    if st is None:
        return "missing"
    if stat.S_ISREG(st.st_mode):
        return "file"
    return "dir" if stat.S_ISDIR(st.st_mode) else "other"


def read_capped(path, limit: int, what: str = "file") -> bytes:
    """The bytes of a regular file of at most ``limit`` bytes (checked before and while reading)."""
    path = input_file(path, what)
    try:
        with open(path, "rb") as f:
            data = f.read(limit + 1)
    except OSError as exc:
        raise DermisError(f"{_short(path)}: cannot read the {what} ({exc.strerror})") from None
    if len(data) > limit:
        raise DermisError(f"{_short(path)}: the {what} is larger than {limit // 1024} KiB; is it the right file?")
    return data


def output_file(path, what: str = "output file") -> Path:
    """A path a file can be written to: its folder exists, its name is one the file system takes."""
    path = Path(path)
    if not path.name:
        raise DermisError(f"{_short(path)}: give the {what} a file name")
    st = _stat(path, what)
    if st is not None and stat.S_ISDIR(st.st_mode):
        raise DermisError(f"{_short(path)}: is a folder; give a file name inside it")
    parent = path.parent
    pst = _stat(parent, what)
    if pst is None:
        raise DermisError(f"{_short(path)}: the folder {_short(parent)} does not exist; create it first")
    if not stat.S_ISDIR(pst.st_mode):
        raise DermisError(f"{_short(path)}: {_short(parent)} is a file, not a folder; choose another {what} path")
    # the atomic writer's temporary name is the target's plus a prefix and a random tail
    if len(os.fsencode(path.name)) > NAME_MAX - 16:
        raise DermisError(f"{_short(path)}: the file name is longer than {NAME_MAX - 16} bytes; shorten it")
    return path


def output_dir(path, what: str = "output folder") -> Path:
    """A folder to write into, created (with its parents) when missing."""
    path = Path(path)
    st = _stat(path, what)
    if st is not None and not stat.S_ISDIR(st.st_mode):
        raise DermisError(f"{_short(path)}: exists and is not a folder")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise DermisError(f"{_short(path)}: cannot create the {what} ({exc.strerror})") from None
    return path


def confined(path, root, where: str) -> Path:
    """``path`` if it resolves (links followed) inside ``root``; else one line naming ``where`` it came from."""
    path = Path(path)
    if root is None:
        return path
    try:
        resolved = path.resolve()
        inside = Path(root).resolve()
    except (OSError, RuntimeError) as exc:
        raise DermisError(f"{where}: cannot resolve {_short(path)} ({exc})") from None
    if resolved != inside and inside not in resolved.parents:
        raise DermisError(f"{where}: {_short(path)} lies outside the confining folder {_short(inside)}; "
                          "scenes rendered with --confine may name files inside it only")
    return path
