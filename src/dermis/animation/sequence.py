"""Frame sequences: the times of ``--time A:B --fps F`` and where each frame goes (``OUT_0000.png`` ..., or
one video when OUT ends in ``.mp4``)."""

from __future__ import annotations

import math
from pathlib import Path

from ..errors import DermisError

MAX_FRAMES = 100_000  # an hour at 24 fps is 86,400
VIDEO_SUFFIXES = (".mp4",)


def parse_time(text: str, what: str = "--time") -> tuple[float, float | None]:
    """``T`` (one moment) or ``A:B`` (the frames from A up to B), in seconds: (start, end or None)."""
    parts = str(text).split(":")
    if len(parts) > 2 or not all(p.strip() for p in parts):
        raise DermisError(f"{what} '{text[:40]}': give seconds, T or A:B (for example 0:2.5)")
    try:
        values = [float(p) for p in parts]
    except ValueError:
        raise DermisError(f"{what} '{text[:40]}': give seconds as numbers, T or A:B (for example 0:2.5)") from None
    if not all(math.isfinite(v) and v >= 0 for v in values):
        raise DermisError(f"{what} '{text[:40]}': times are seconds, 0 or more")
    if len(values) == 2 and not values[1] > values[0]:
        raise DermisError(f"{what} '{text[:40]}': the end must come after the start")
    return values[0], (values[1] if len(values) == 2 else None)


def frame_times(start: float, end: float, fps: float) -> list[float]:
    """The moments from ``start`` up to (not including) ``end``, ``fps`` a second: a loop's end is its start,
    so a sequence played on repeat shows no frame twice."""
    if not (isinstance(fps, (int, float)) and math.isfinite(fps) and 0 < fps <= 1000):
        raise DermisError(f"--fps {fps!r:.20}: give frames a second between 0 and 1000 (for example 24)")
    count = max(1, math.ceil((end - start) * fps - 1e-9))
    if count > MAX_FRAMES:
        raise DermisError(f"--time {start:g}:{end:g} at --fps {fps:g} is {count} frames; dermis renders at most "
                          f"{MAX_FRAMES} in one sequence (split it)")
    return [start + i / fps for i in range(count)]


def is_video(out: Path) -> bool:
    return Path(out).suffix.lower() in VIDEO_SUFFIXES


def frame_path(out: Path, index: int, count: int) -> Path:
    """``head.png`` -> ``head_0000.png``: four digits at least, more when the sequence needs them."""
    out = Path(out)
    digits = max(4, len(str(count - 1)))
    return out.with_name(f"{out.stem}_{index:0{digits}d}{out.suffix}")
