"""Values read from a user's file (a scene file, its [skin] table), checked: type, finiteness, range.

A number is a number (not text, not ``true``, not a list); an integer too large for a float is "too
large", not ``inf``; every mistake is one DermisError line naming where the value sits.
"""

from __future__ import annotations

import math

from .errors import DermisError, short_repr


def type_name(value) -> str:
    return {bool: "true/false", int: "an integer", float: "a number", str: "text", list: "a list",
            dict: "a table"}.get(type(value), type(value).__name__)


def shown(value) -> str:
    """A value for an error line: short, whatever it is (a 5,000-digit integer prints as its size)."""
    if isinstance(value, int) and not isinstance(value, bool) and abs(value) > 10**15:
        return f"an integer of {len(str(abs(value))) if abs(value) < 10**4000 else 'thousands of'} digits"
    return short_repr(value)


def number(value, where: str, lo: float, hi: float) -> float:
    """A finite number in [lo, hi]; text, true/false, lists and integers too large for a float are refused."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise DermisError(f"{where}: expected a number, got {type_name(value)} {shown(value)}")
    try:
        x = float(value)
    except OverflowError:
        raise DermisError(f"{where}: {shown(value)} is too large; expected a number in [{lo:g}, {hi:g}]") from None
    if not math.isfinite(x) or not lo <= x <= hi:
        exact = f"{x:g}" if not math.isfinite(x) or float(f"{x:g}") == x else repr(x)
        raise DermisError(f"{where} = {exact} is out of range [{lo:g}, {hi:g}]")
    return x


def triple(value, where: str, lo: float, hi: float, names: str = "x, y, z") -> tuple[float, float, float]:
    """Three numbers, each as :func:`number`."""
    if not isinstance(value, list) or len(value) != 3:
        raise DermisError(f"{where}: expected three numbers [{names}], got {type_name(value)} {shown(value)}")
    return tuple(number(v, f"{where}[{i}]", lo, hi) for i, v in enumerate(value))


def text(value, where: str, choices: tuple[str, ...] | None = None) -> str:
    if not isinstance(value, str):
        expect = f"one of {', '.join(choices)}" if choices else "text"
        raise DermisError(f"{where}: expected {expect}, got {type_name(value)} {shown(value)}")
    if choices is not None and value not in choices:
        raise DermisError(f"{where}: '{value[:60]}' is not one of {', '.join(choices)}")
    return value


def a_list(value, where: str) -> list:
    if not isinstance(value, list):
        raise DermisError(f"{where}: expected a list, got {type_name(value)} {shown(value)}")
    return value


def boolean(value, where: str) -> bool:
    if not isinstance(value, bool):
        raise DermisError(f"{where}: expected true or false, got {type_name(value)} {shown(value)}")
    return value


def table(value, where: str, keys: tuple[str, ...] | None = None) -> dict:
    if not isinstance(value, dict):
        raise DermisError(f"{where}: expected a table ([{where.rsplit(' ', 1)[-1]}] or {{ ... }}), "
                          f"got {type_name(value)} {shown(value)}")
    if keys is not None:
        unknown = sorted(str(k) for k in value if k not in keys)
        if unknown:
            raise DermisError(f"{where}: unknown key(s) {', '.join(k[:40] for k in unknown[:5])}; known: {', '.join(keys)}")
    return value
