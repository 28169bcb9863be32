"""Keeping native libraries' own stderr lines and raw Python warnings away from the user.

libjpeg, libtiff, OpenEXR, OpenCV and Mesa write to file descriptor 2 directly when they read a
damaged file or start up, before dermis has said a word; numpy, Pillow and trimesh speak through Python
warnings. While they work, :func:`quiet_native_output` points descriptor 2 at a temporary file (Python's
own ``sys.stderr`` keeps the terminal, so dermis' messages, its progress bars and real tracebacks still
show) and ignores warnings, so the user reads only dermis' own lines. Where a warning means something
(Pillow's), the reader records it itself and turns it into a notice or an error.
``DERMIS_NATIVE_STDERR=1`` lets everything through, for debugging a driver or a decoder.

The redirection is process-wide and reference-counted: nested and concurrent uses share one.
"""

from __future__ import annotations

import os
import sys
import tempfile
import threading
import warnings
from contextlib import contextmanager

_lock = threading.Lock()
_users = 0
_saved: dict = {}


def _passthrough() -> bool:
    return os.environ.get("DERMIS_NATIVE_STDERR", "") not in ("", "0")


def _fileno(stream) -> int | None:
    try:
        return stream.fileno()
    except (OSError, ValueError, AttributeError):
        return None


def _start() -> None:
    _saved["filters"] = warnings.filters[:]
    warnings.simplefilter("ignore")
    try:
        sys.stderr.flush()
        fd = os.dup(2)
    except (OSError, ValueError, AttributeError):  # no descriptor 2 (a daemon): nothing to hide
        return
    sink = tempfile.TemporaryFile()
    os.dup2(sink.fileno(), 2)
    _saved.update(fd=fd, sink=sink, stream=sys.stderr)
    # Python-level writers keep the terminal through a duplicate of the old descriptor 2, unless a
    # caller already replaced sys.stderr (a test runner capturing it), which then stays as it is.
    if _fileno(sys.stderr) == 2:
        sys.stderr = os.fdopen(os.dup(fd), "w", buffering=1, encoding=sys.stderr.encoding,
                               errors="backslashreplace")


def _stop() -> None:
    warnings.filters[:] = _saved.pop("filters")
    if "fd" not in _saved:
        return
    stream = _saved.pop("stream")
    if sys.stderr is not stream:
        sys.stderr.flush()
        sys.stderr.close()
        sys.stderr = stream
    fd = _saved.pop("fd")
    os.dup2(fd, 2)
    os.close(fd)
    _saved.pop("sink").close()


@contextmanager
def quiet_native_output():
    """Inside the block, descriptor 2 and raw warnings are silenced (see the module's doc)."""
    global _users
    if _passthrough():
        yield
        return
    with _lock:
        if _users == 0:
            _start()
        _users += 1
    try:
        yield
    finally:
        with _lock:
            _users -= 1
            if _users == 0:
                _stop()
