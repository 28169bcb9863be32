"""Shader hot reload: poll the shader folder's mtimes, drop the renderer's compiled programs.

The renderer compiles programs lazily and caches them (``_programs``, ``_vaos``); after
dropping them the next frame compiles the edited sources. A compile error is the
viewer's to show; nothing here raises for it.
"""

from __future__ import annotations

import time
from pathlib import Path

from ..render import shader_source

POLL_SECONDS = 1.0


def shader_files() -> dict[str, tuple[int, int]]:
    """name -> (mtime_ns, size) of every file in the shader folder."""
    folder = Path(str(shader_source.shader_dir()))
    found = {}
    try:
        entries = list(folder.iterdir())
    except OSError:
        return found
    for path in entries:
        try:
            stat = path.stat()
        except OSError:
            continue
        if path.is_file():
            found[path.name] = (stat.st_mtime_ns, stat.st_size)
    return found


class ShaderWatcher:
    """``poll()`` is True once after any shader file changed, appeared or went away; it looks at most once per ``interval``."""

    def __init__(self, interval: float = POLL_SECONDS, clock=time.monotonic):
        self.interval = interval
        self.clock = clock
        self._seen = shader_files()
        self._last = clock()

    def poll(self, force: bool = False) -> bool:
        now = self.clock()
        if not force and now - self._last < self.interval:
            return False
        self._last = now
        current = shader_files()
        changed = current != self._seen
        self._seen = current
        return changed


def drop_programs(renderer) -> None:
    """Forget the shader sources read so far and the renderer's compiled programs and VAOs.

    VAOs are released first: each refers to a program.
    """
    shader_source.clear_cache()
    renderer.invalidate()  # packs and shadow maps were drawn by the old programs; cell quads refer to them
    for vao in renderer._vaos.values():
        vao.release()
    renderer._vaos.clear()
    for program in renderer._programs.values():
        program.release()
    renderer._programs.clear()
