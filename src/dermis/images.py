"""Reading and writing images: PNG/JPEG/TIFF through Pillow, EXR through OpenEXR.

Every write is atomic: the pixels go to a temporary file beside the target, which
is renamed over it only once complete, so a failure never leaves a partial file.
Arrays are (H, W, C) with row 0 at the top of the image.
"""

from __future__ import annotations

import os
import tempfile
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from .errors import DermisError

EXR_SUFFIXES = {".exr"}
LDR_SUFFIXES = {".png", ".jpg", ".jpeg", ".tif", ".tiff", ".bmp", ".tga", ".webp"}


@contextmanager
def atomic_path(target: str | os.PathLike):
    """Yield a temporary path beside ``target``; rename it over ``target`` on success."""
    target = Path(target)
    if not target.parent.exists():
        raise DermisError(f"{target}: the folder {target.parent} does not exist; create it first")
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=target.suffix, dir=target.parent)
    os.close(fd)
    umask = os.umask(0)
    os.umask(umask)
    try:
        yield Path(tmp)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; a written image gets the usual permissions
        os.replace(tmp, target)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def linear_to_srgb(linear: np.ndarray) -> np.ndarray:
    """IEC 61966-2-1 sRGB transfer function, for values in [0, 1]."""
    x = np.clip(linear, 0.0, 1.0)
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1.0 / 2.4) - 0.055)


def srgb_to_linear(encoded: np.ndarray) -> np.ndarray:
    """Inverse of :func:`linear_to_srgb`."""
    x = np.clip(encoded, 0.0, 1.0)
    return np.where(x <= 0.04045, x / 12.92, np.power((x + 0.055) / 1.055, 2.4))


def write_png(path, srgb: np.ndarray) -> None:
    """Write already sRGB-encoded values (uint8, or floats in [0, 1]) as an 8-bit PNG."""
    from PIL import Image

    if srgb.dtype != np.uint8:
        srgb = np.clip(np.rint(np.asarray(srgb, np.float64) * 255.0), 0, 255).astype(np.uint8)
    mode = {1: "L", 3: "RGB", 4: "RGBA"}[srgb.shape[2] if srgb.ndim == 3 else 1]
    image = Image.fromarray(srgb if srgb.ndim == 2 or srgb.shape[2] > 1 else srgb[:, :, 0], mode)
    with atomic_path(path) as tmp:
        image.save(tmp, format="PNG")


def write_exr(path, linear: np.ndarray, half: bool = True) -> None:
    """Write linear-light values as an EXR (half floats by default, ZIP compressed)."""
    import OpenEXR

    data = np.ascontiguousarray(linear, dtype=np.float16 if half else np.float32)
    channels = {3: "RGB", 4: "RGBA", 1: "Y"}[data.shape[2]]
    if channels == "Y":
        data = data[:, :, 0]
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    with atomic_path(path) as tmp:
        OpenEXR.File(header, {channels: data}).write(str(tmp))


def read_exr(path) -> np.ndarray:
    """Read an EXR as float32 (H, W, C)."""
    import OpenEXR

    try:
        with OpenEXR.File(str(path)) as exr:
            channels = exr.channels()
            for name in ("RGBA", "RGB"):
                if name in channels:
                    return np.asarray(channels[name].pixels, np.float32)
            first = next(iter(channels.values())).pixels
            return np.asarray(first, np.float32).reshape(first.shape[0], first.shape[1], -1)
    except DermisError:
        raise
    except Exception as exc:  # OpenEXR raises bare Exceptions for unreadable files
        raise DermisError(f"{path}: not a readable EXR image ({exc})") from None


def read_image(path) -> np.ndarray:
    """Read an image file into (H, W, C) with its stored values, unconverted.

    8-bit files give uint8, 16-bit files uint16, EXR float32. The caller decides
    the colour space; this function never guesses one.
    """
    path = Path(path)
    if not path.is_file():
        raise DermisError(f"{path}: image file not found")
    if path.suffix.lower() in EXR_SUFFIXES:
        return read_exr(path)
    from PIL import Image, UnidentifiedImageError

    try:
        with Image.open(path) as image:
            image.load()
            if image.mode in ("I;16", "I;16B", "I;16L", "I"):
                data = np.asarray(image, dtype=np.uint16 if image.mode.startswith("I;16") else np.int32)
                if data.dtype == np.int32:
                    data = np.clip(data, 0, 65535).astype(np.uint16)
            elif image.mode in ("L", "RGB", "RGBA", "LA"):
                data = np.asarray(image)
            else:
                data = np.asarray(image.convert("RGBA" if "A" in image.mode else "RGB"))
    except (UnidentifiedImageError, OSError, SyntaxError, ValueError) as exc:
        raise DermisError(f"{path}: not a readable image ({exc}); re-export it as PNG or JPEG") from None
    if data.ndim == 2:
        data = data[:, :, None]
    return np.ascontiguousarray(data)


def to_unit_float(data: np.ndarray) -> np.ndarray:
    """Stored values to float32 in [0, 1] (floats pass through)."""
    if data.dtype == np.uint8:
        return data.astype(np.float32) / 255.0
    if data.dtype == np.uint16:
        return data.astype(np.float32) / 65535.0
    return data.astype(np.float32)
