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
from .native_output import quiet_native_output
from .user_paths import input_file, output_file

EXR_SUFFIXES = {".exr"}
LDR_SUFFIXES = {".png", ".jpg", ".jpeg", ".tif", ".tiff", ".bmp", ".tga", ".webp"}


@contextmanager
def atomic_path(target: str | os.PathLike):
    """Yield a temporary path beside ``target``; rename it over ``target`` on success."""
    target = output_file(target)
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name[:200]}.", suffix=target.suffix[:10], dir=target.parent)
    except OSError as exc:
        raise DermisError(f"{target}: cannot write into {target.parent} ({exc.strerror})") from None
    os.close(fd)
    umask = os.umask(0)
    os.umask(umask)
    try:
        yield Path(tmp)
        try:
            os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; a written image gets the usual permissions
            os.replace(tmp, target)
        except OSError as exc:
            raise DermisError(f"{target}: cannot write it ({exc.strerror})") from None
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


def write_png(path, srgb: np.ndarray, compress_level: int = 6) -> None:
    """Write already sRGB-encoded values (uint8, or floats in [0, 1]) as an 8-bit PNG (zlib
    ``compress_level`` 0-9: Pillow's 6 by default; batches use 1, several times faster)."""
    from PIL import Image

    if srgb.dtype != np.uint8:
        srgb = np.clip(np.rint(np.asarray(srgb, np.float64) * 255.0), 0, 255).astype(np.uint8)
    mode = {1: "L", 3: "RGB", 4: "RGBA"}[srgb.shape[2] if srgb.ndim == 3 else 1]
    image = Image.fromarray(srgb if srgb.ndim == 2 or srgb.shape[2] > 1 else srgb[:, :, 0], mode)
    with atomic_path(path) as tmp:
        image.save(tmp, format="PNG", compress_level=int(compress_level))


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


# The largest image dermis reads: a side of 16384 texels (what GL 4.5 drivers commonly allow, and 4x the
# largest skin maps in use) and as many pixels as a 16384² square. Pillow's own limit (89 M pixels) is
# replaced by this one, checked from the header before anything is decoded.
MAX_IMAGE_SIDE = 16384
MAX_IMAGE_PIXELS = MAX_IMAGE_SIDE * MAX_IMAGE_SIDE


def check_image_header(size, where) -> None:
    """Refuse an image whose header claims more pixels than dermis reads (before decoding a byte)."""
    w, h = (int(v) for v in size)
    if w < 1 or h < 1:
        raise DermisError(f"{where}: the image is {w}x{h} pixels; it is empty or corrupt")
    if max(w, h) > MAX_IMAGE_SIDE or w * h > MAX_IMAGE_PIXELS:
        raise DermisError(f"{where}: the image claims {w}x{h} pixels, more than dermis reads "
                          f"({MAX_IMAGE_SIDE} a side); resize it, or the file is corrupt")


def _reason(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return (text or type(exc).__name__)[:160]


def read_exr(path) -> np.ndarray:
    """Read an EXR as float32 (H, W, C)."""
    import contextlib
    import io

    import OpenEXR

    # OpenEXR's binding prints its own "Warning: Exception raised reading pixel data" through Python's
    # stdout before raising: kept with the rest of what the library says, off the user's terminal
    library_says = contextlib.redirect_stdout(io.StringIO())
    try:
        with quiet_native_output(), library_says, OpenEXR.File(str(path), header_only=True) as exr:
            window = exr.header().get("dataWindow")
        if window is not None:
            (x0, y0), (x1, y1) = (tuple(int(v) for v in corner) for corner in window)
            check_image_header((x1 - x0 + 1, y1 - y0 + 1), path)
        with quiet_native_output(), contextlib.redirect_stdout(io.StringIO()), OpenEXR.File(str(path)) as exr:
            channels = exr.channels()
            for name in ("RGBA", "RGB"):
                if name in channels:
                    data = np.asarray(channels[name].pixels, np.float32)
                    break
            else:
                first = next(iter(channels.values())).pixels
                data = np.asarray(first, np.float32).reshape(first.shape[0], first.shape[1], -1)
    except DermisError:
        raise
    except Exception as exc:  # OpenEXR raises bare Exceptions (and others) for unreadable files
        raise DermisError(f"{path}: not a readable EXR image ({_reason(exc)})") from None
    if data.ndim != 3 or data.shape[2] < 1 or data.size == 0:
        raise DermisError(f"{path}: not a usable EXR image (no pixel channels)")
    return data


def read_image(path, notices: list[str] | None = None) -> np.ndarray:
    """Read an image file into (H, W, C) with its stored values, unconverted.

    8-bit files give uint8, 16-bit files uint16, EXR float32. The caller decides
    the colour space; this function never guesses one. What the decoder warns about (bad EXIF, an odd
    palette) is appended to ``notices``; a damaged file is one DermisError.
    """
    import warnings

    path = input_file(path, "image file")
    if path.suffix.lower() in EXR_SUFFIXES:
        return read_exr(path)
    from PIL import Image

    pillow_limit, Image.MAX_IMAGE_PIXELS = Image.MAX_IMAGE_PIXELS, None  # check_image_header's instead
    try:
        with quiet_native_output(), warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            with Image.open(path) as image:
                check_image_header(image.size, path)
                image.load()
                if image.mode in ("I;16", "I;16B", "I;16L", "I"):
                    data = np.asarray(image, dtype=np.uint16 if image.mode.startswith("I;16") else np.int32)
                    if data.dtype == np.int32:
                        data = np.clip(data, 0, 65535).astype(np.uint16)
                elif image.mode in ("L", "RGB", "RGBA", "LA"):
                    data = np.asarray(image)
                else:
                    data = np.asarray(image.convert("RGBA" if "A" in image.mode else "RGB"))
    except DermisError:
        raise
    except Exception as exc:  # a decoder of untrusted bytes: Pillow's plugins raise many types
        raise DermisError(f"{path}: not a readable image ({_reason(exc)}); re-export it as PNG or JPEG") from None
    finally:
        Image.MAX_IMAGE_PIXELS = pillow_limit  # Pillow's own, for the caller's other uses of it
    if notices is not None:
        notices.extend(f"{path}: {_reason(w.message)}" for w in caught)
    if data.ndim == 2:
        data = data[:, :, None]
    if data.ndim != 3 or data.size == 0 or data.dtype.kind not in "uif":
        raise DermisError(f"{path}: not a usable image (decoded to {data.shape} {data.dtype})")
    return np.ascontiguousarray(data)


def to_unit_float(data: np.ndarray) -> np.ndarray:
    """Stored values to float32 in [0, 1] (floats pass through)."""
    if data.dtype == np.uint8:
        return data.astype(np.float32) / 255.0
    if data.dtype == np.uint16:
        return data.astype(np.float32) / 65535.0
    return data.astype(np.float32)
