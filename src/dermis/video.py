"""Writing a frame sequence as one H.264 video (``.mp4``), through the ffmpeg that imageio-ffmpeg ships.

The file appears only when the last frame is in (written beside it, then renamed); ffmpeg's own chatter
stays off the terminal (its log level is ``error``, and a failure is said in one line).
"""

from __future__ import annotations

from contextlib import contextmanager
from pathlib import Path

import numpy as np

from .errors import DermisError
from .images import atomic_path

INSTALL_HINT = "pip install 'dermis[video]' (imageio-ffmpeg), or give OUT as a .png for an image sequence"


def check_video_size(size) -> None:
    """H.264 in the yuv420p every player reads halves the colour's resolution: even sizes only."""
    w, h = size
    if w % 2 or h % 2:
        raise DermisError(f"--size {w}x{h}: an .mp4 needs an even width and height (for example {w + w % 2}x{h + h % 2})")


def _ffmpeg():
    try:
        import imageio_ffmpeg
    except ImportError:
        raise DermisError(f"writing .mp4 needs imageio-ffmpeg, which is not installed; {INSTALL_HINT}") from None
    return imageio_ffmpeg


@contextmanager
def video_writer(path: str | Path, size, fps: float):
    """Yield ``write(frame)`` for (H, W, 3 or 4) uint8 sRGB frames; the video lands at ``path`` at the end."""
    check_video_size(size)
    ffmpeg = _ffmpeg()
    with atomic_path(path) as tmp:
        writer = ffmpeg.write_frames(str(tmp), tuple(size), fps=float(fps), codec="libx264", pix_fmt_out="yuv420p",
                                     quality=8, macro_block_size=1, ffmpeg_log_level="error")
        try:
            writer.send(None)  # starts ffmpeg
            yield lambda frame: writer.send(np.ascontiguousarray(np.asarray(frame)[..., :3], np.uint8))
        except (OSError, RuntimeError, BrokenPipeError) as exc:
            raise DermisError(f"{path}: ffmpeg could not write the video ({' '.join(str(exc).split())[:160]})") from None
        finally:
            writer.close()
