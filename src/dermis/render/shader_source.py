"""GLSL sources from the package's shader folder, with ``#include`` and variant defines.

A program is made from a small file per stage that includes the term files it
needs; a technique switch becomes a ``#define``, so each variant compiles once
and is cached by the renderer.
"""

from __future__ import annotations

import re
from functools import lru_cache
from importlib import resources

GLSL_VERSION = "#version 330 core"
_INCLUDE = re.compile(r'^\s*#include\s+"([^"]+)"\s*$', re.MULTILINE)
_shader_dir_override: str | None = None


def shader_dir():
    """The folder shader files are read from (the package's, unless overridden for hot reload)."""
    if _shader_dir_override:
        from pathlib import Path

        return Path(_shader_dir_override)
    return resources.files("dermis") / "shaders"


@lru_cache(maxsize=None)
def _read(name: str) -> str:
    from ..errors import ShaderError

    try:
        return (shader_dir() / name).read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise ShaderError(f"the shader file {name} is missing or unreadable from {shader_dir()} "
                          f"({getattr(exc, 'strerror', None) or exc}); the installation is incomplete: "
                          "reinstall dermis") from None


def clear_cache() -> None:
    _read.cache_clear()


def expand(name: str, _included: set[str] | None = None) -> str:
    """The text of ``name`` with every ``#include "file"`` replaced, each file once in the whole program."""
    included = set() if _included is None else _included
    included.add(name)

    def include(match: re.Match) -> str:
        child = match.group(1)
        if child in included:
            return f"// {child} already included"
        return f"// begin {child}\n{expand(child, included)}\n// end {child}"

    return _INCLUDE.sub(include, _read(name))


def expand_all(names) -> str:
    """Several files' text one after another, each included file once among them all."""
    included: set[str] = set()
    return "\n".join(expand(name, included) for name in names if name not in included)


def build(name: str, defines: dict[str, object] | None = None, prelude: str = "") -> str:
    """Full source: version line, defines, generated declarations, then the expanded file."""
    lines = [GLSL_VERSION]
    for key, value in sorted((defines or {}).items()):
        lines.append(f"#define {key} {value}" if value is not True else f"#define {key}")
    if prelude:
        lines.append(prelude)
    lines.append("#line 1")
    lines.append(expand(name))
    return "\n".join(lines) + "\n"


def set_uniform(program, name: str, value) -> None:
    """Set a uniform the program declares; the compiler drops unused ones (and the raster floor has none)."""
    if name in program:
        program[name].value = value
