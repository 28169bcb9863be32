"""Writing a rendered frame: the suffix picks PNG (8-bit sRGB) or EXR (linear half floats)."""

from __future__ import annotations

from pathlib import Path

from .errors import DermisError
from .images import write_exr, write_png
from .user_paths import kind_of, output_file

OUTPUT_SUFFIXES = (".png", ".exr")


def output_encoding(path: str | Path) -> str:
    """The encoding a renderer must produce for ``path``: ``srgb`` for PNG, ``linear`` for EXR."""
    suffix = Path(path).suffix.lower()
    if suffix == ".png":
        return "srgb"
    if suffix == ".exr":
        return "linear"
    raise DermisError(f"{path}: cannot write '{suffix or 'no suffix'}' images; use .png (sRGB) or .exr (linear)")


def check_output_path(path: str | Path) -> Path:
    path = Path(path)
    if kind_of(path, "output image") == "dir":
        raise DermisError(f"{path}: is a folder; give a file name such as {path / 'head.png'}")
    output_encoding(path)
    return output_file(path, "output image")


def check_frame(image, what: str = "the frame") -> None:
    """Refuse to deliver a frame that shows nothing: no pixel covered by the mesh (the camera looks away
    or sits inside the head), or pixels that are not finite numbers."""
    import numpy as np

    data = np.asarray(image)
    if data.dtype.kind == "f" and not np.isfinite(data).all():
        bad = int((~np.isfinite(data)).any(axis=-1).sum())
        raise DermisError(f"{what} has {bad} pixels that are NaN or infinite; the scene's values are out of "
                          "what float32 shading can hold (check the lights, camera and mesh scale)")
    if data.ndim == 3 and data.shape[2] == 4 and not data[..., 3].max() > 0:
        raise DermisError(f"{what} shows nothing of the mesh: the camera looks away from it or sits inside it; "
                          "check [camera] position and target (or use --view)")


def write_image(path: str | Path, image, png_compression: int = 6) -> None:
    """Write a frame from ``Renderer.render`` (encoding matching the suffix), atomically; a PNG with
    zlib level ``png_compression``.

    The background is already composited, so the file is opaque RGB; the array's alpha
    (coverage) stays available to API users. A frame that shows nothing of the mesh, or holds NaN, is
    refused (:func:`check_frame`) rather than written.
    """
    path = check_output_path(path)
    check_frame(image, f"the frame for {path}")
    rgb = image[..., :3]
    if output_encoding(path) == "srgb":
        write_png(path, rgb, png_compression)
    else:
        write_exr(path, rgb)
