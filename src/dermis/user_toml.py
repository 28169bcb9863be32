"""A user's TOML file (a scene file, a look file, a batch job), read safely: a regular file of a sane size,
UTF-8, arrays and tables nested no deeper than a person writes; every mistake one line naming the file.
"""

from __future__ import annotations

import tomllib
from pathlib import Path

from .errors import DermisError
from .user_paths import read_capped

MAX_TOML_BYTES = 1 << 20  # a scene file is a few hundred bytes, a saved look a few kilobytes; a megabyte is a wrong file
MAX_NESTING = 64  # arrays and inline tables inside each other; a scene nests 3 deep, tomllib recurses per level


def _nesting_depth(text: str) -> int:
    """How deep arrays and inline tables nest, strings and comments skipped (a pre-check: tomllib recurses
    once per level, and near the interpreter's limit its unwinding prints on its own)."""
    depth = deepest = 0
    quote = None
    i, n = 0, len(text)
    while i < n:
        c = text[i]
        if quote:
            if c == "\\" and quote == '"':
                i += 2
                continue
            if c == quote or c == "\n":
                quote = None
        elif c in "\"'":
            quote = c
        elif c == "#":
            end = text.find("\n", i)
            i = n if end < 0 else end
            continue
        elif c in "[{":
            depth += 1
            deepest = max(deepest, depth)
        elif c in "]}":
            depth = max(depth - 1, 0)
        i += 1
    return deepest


def read_toml(path: Path, what: str = "scene file") -> dict:
    """The file's table: a regular file, UTF-8, valid TOML, of a sane size and depth; ``what`` names
    the kind of file in the errors."""
    raw = read_capped(path, MAX_TOML_BYTES, what)
    try:
        source = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw[: exc.start].count(b"\n") + 1
        raise DermisError(f"{path}: line {line} is not UTF-8 text (byte 0x{raw[exc.start]:02x}); "
                          f"save the {what} as UTF-8") from None
    if _nesting_depth(source) > MAX_NESTING:
        raise DermisError(f"{path}: not a valid {what} (arrays or tables nested more than {MAX_NESTING} deep)")
    try:
        return tomllib.loads(source)
    except tomllib.TOMLDecodeError as exc:
        raise DermisError(f"{path}: not a valid {what} ({exc})") from None
    except RecursionError:
        raise DermisError(f"{path}: not a valid {what} (arrays or tables nested too deep)") from None
    except ValueError as exc:  # an integer past Python's 4,300-digit conversion limit
        raise DermisError(f"{path}: not a valid {what} ({' '.join(str(exc).split())[:120]})") from None
