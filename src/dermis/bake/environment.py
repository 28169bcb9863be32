"""Environment light as cube maps: the paper's diffuse cube (§3.2) and blurred reflection cube (§4).

A radiance environment (an equirectangular HDR, or the procedural default) is resampled
onto a cube and projected onto 9 spherical harmonics; the diffuse cube stores the
irradiance E(n)/pi it implies [Ramamoorthi & Hanrahan 2001], so the shader's lookup by
the normal-mapped normal gives diffuse light directly. The reflection cube stores
radiance as a prefiltered mip chain: level 0 is the radiance itself, each next level half
the size and convolved with a wider normalised Phong lobe, so the shader's
``textureLod(t_env_radiance, R, blur)`` reads the paper's "blurred environment".

Cube faces follow OpenGL's order and orientation (+X, -X, +Y, -Y, +Z, -Z; table 8.19 of
the GL 4.5 spec); row 0 of a face is its t = 0 edge, as uploaded.

Equirectangular images (the Poly Haven / panorama-viewer convention), +Y up::

    u = 0.5 + atan2(d.x, -d.z) / (2 pi)     column: u * width; u = 0.5 (the centre column) looks toward -Z,
                                            u = 0.75 toward +X, u = 0 and 1 (the seam) toward +Z
    v = acos(d.y) / pi                      row: v * height; row 0 (the top) is straight up (+Y)

So a default camera looking down -Z sees the middle of the image, the right half of
the image lies to its right. Heads face +Z: the image's left and right edges light the face.

A baked environment folder (:func:`save_environment`, :func:`load_environment`)::

    environment.json    format, source, sizes, the SH9 coefficients (9 x RGB); written last
    irradiance.exr      the diffuse cube, float32
    radiance_<k>.exr    reflection level k (k = 0: full size), float32

Every cube image has the six faces stacked vertically in OpenGL order, (6 n, n, 3): face f
is rows f*n to (f+1)*n - 1, each face with row 0 at its t = 0 edge.
"""

from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

from ..errors import DermisError
from ..native_output import quiet_native_output
from ..user_paths import input_file, kind_of, read_capped

FACE_NAMES = ("+x", "-x", "+y", "-y", "+z", "-z")
IMAGE_SUFFIXES = (".hdr", ".exr")
FOLDER_FORMAT = "dermis-environment"
FOLDER_VERSION = 1
MAX_RADIANCE = 1e9  # linear radiance of an environment pixel: the sun in a capture is about 1e5
_ASPECT_TOLERANCE = 0.01  # equirect width / height must be 2 within 1 % (or one pixel)


def _cube_vectors(tc: np.ndarray, sc: np.ndarray) -> np.ndarray:
    """Unnormalised directions of cube coordinates (tc down the rows, sc along the columns, in [-1, 1])."""
    one = np.ones_like(sc)
    return np.stack([
        np.stack([one, -tc, -sc], -1),    # +X: sc = -z, tc = -y
        np.stack([-one, -tc, sc], -1),    # -X: sc = +z, tc = -y
        np.stack([sc, one, tc], -1),      # +Y: sc = +x, tc = +z
        np.stack([sc, -one, -tc], -1),    # -Y: sc = +x, tc = -z
        np.stack([sc, -tc, one], -1),     # +Z: sc = +x, tc = -y
        np.stack([-sc, -tc, -one], -1),   # -Z: sc = -x, tc = -y
    ])


def face_directions(size: int) -> np.ndarray:
    """Unit direction through the centre of every texel: (6, size, size, 3), [face, row t, column s]."""
    c = (np.arange(size) + 0.5) / size * 2.0 - 1.0
    tc, sc = np.meshgrid(c, c, indexing="ij")  # tc varies down the rows, sc along the columns
    faces = _cube_vectors(tc, sc)
    return faces / np.linalg.norm(faces, axis=-1, keepdims=True)


def texel_solid_angles(size: int) -> np.ndarray:
    """Solid angle of every texel of one face, (size, size); the six faces sum to 4 pi."""
    edges = np.linspace(-1.0, 1.0, size + 1)
    x, y = np.meshgrid(edges, edges, indexing="ij")
    corner = np.arctan2(x * y, np.sqrt(x * x + y * y + 1.0))  # area element integral
    return corner[1:, 1:] - corner[:-1, 1:] - corner[1:, :-1] + corner[:-1, :-1]


def sh9_basis(d: np.ndarray) -> np.ndarray:
    """Real spherical harmonics up to l = 2 at unit directions d (..., 3) -> (..., 9)."""
    x, y, z = d[..., 0], d[..., 1], d[..., 2]
    return np.stack([
        0.282095 * np.ones_like(x),
        0.488603 * y, 0.488603 * z, 0.488603 * x,
        1.092548 * x * y, 1.092548 * y * z, 0.315392 * (3.0 * z * z - 1.0),
        1.092548 * x * z, 0.546274 * (x * x - y * y),
    ], -1)


# Convolution of radiance with the clamped cosine, per band (Ramamoorthi & Hanrahan 2001).
_COSINE_BANDS = np.array([np.pi, *[2.0 * np.pi / 3.0] * 3, *[np.pi / 4.0] * 5])


def project_sh9(faces: np.ndarray) -> np.ndarray:
    """SH9 coefficients (9, 3) of a radiance cube (6, n, n, 3)."""
    n = faces.shape[1]
    basis = sh9_basis(face_directions(n))  # (6, n, n, 9)
    weights = np.broadcast_to(texel_solid_angles(n), (6, n, n))[..., None]
    return np.einsum("fijk,fijc->kc", basis * weights, faces)


def irradiance_sh9(coefficients: np.ndarray) -> np.ndarray:
    """Radiance SH9 (9, 3) to the SH9 of E(n)/pi: the cosine convolution folded in (what the shader sums)."""
    return coefficients * _COSINE_BANDS[:, None] / np.pi


def irradiance_from_sh9(coefficients: np.ndarray, directions: np.ndarray) -> np.ndarray:
    """Diffuse radiance E(n)/pi for unit normals (..., 3): a white Lambertian surface's brightness."""
    return np.maximum(sh9_basis(directions) @ irradiance_sh9(coefficients), 0.0)


def procedural_radiance(d: np.ndarray) -> np.ndarray:
    """A studio-like default world: a soft sky above, a warm key area to the front-right, a dim floor.

    Heads face +Z; the environment is brighter above and in front, so the face reads well.
    """
    y = d[..., 1]
    sky = np.array([0.55, 0.62, 0.75]) * (0.5 + 0.5 * np.clip(y, 0, 1))[..., None]
    ground = np.array([0.16, 0.13, 0.11]) * np.clip(-y, 0, 1)[..., None] ** 0.5
    horizon = np.array([0.35, 0.33, 0.31]) * np.exp(-8.0 * y * y)[..., None]
    key_dir = np.array([0.55, 0.45, 0.70]) / np.linalg.norm([0.55, 0.45, 0.70])
    key = np.array([5.0, 4.4, 3.8]) * np.exp(18.0 * ((d @ key_dir) - 1.0))[..., None]
    rim_dir = np.array([-0.4, 0.3, -0.87]) / np.linalg.norm([-0.4, 0.3, -0.87])
    rim = np.array([1.2, 1.3, 1.5]) * np.exp(14.0 * ((d @ rim_dir) - 1.0))[..., None]
    return np.where((y >= 0)[..., None], sky, ground) + horizon + key + rim


# --- equirectangular images -----------------------------------------------------------------------
def direction_to_equirect(d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(u, v) in [0, 1] of unit directions (..., 3), in the module's equirect convention."""
    u = 0.5 + np.arctan2(d[..., 0], -d[..., 2]) / (2.0 * np.pi)
    v = np.arccos(np.clip(d[..., 1], -1.0, 1.0)) / np.pi
    return u, v


def equirect_to_direction(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Unit directions (..., 3) of equirect coordinates; the inverse of :func:`direction_to_equirect`."""
    theta, phi = np.pi * np.asarray(v), 2.0 * np.pi * (np.asarray(u) - 0.5)
    s = np.sin(theta)
    return np.stack([s * np.sin(phi), np.cos(theta), -s * np.cos(phi)], -1)


def read_environment_image(path) -> np.ndarray:
    """An equirectangular ``.hdr`` (Radiance RGBE) or ``.exr`` as (H, W, 3) float32 linear RGB.

    Negative values (filtering ringing some tools write into EXRs) are clamped to 0.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in IMAGE_SUFFIXES:
        raise DermisError(f"{path}: an environment image must be an equirectangular .hdr or .exr, not '{suffix or path.name}'")
    input_file(path, "environment image")
    if suffix == ".exr":
        from ..images import read_exr

        data = read_exr(path)
    else:
        data = _read_hdr(path)
    if data.ndim != 3 or data.shape[0] < 2 or data.shape[1] < 2:
        raise DermisError(f"{path}: not a usable environment image (shape {data.shape})")
    if data.shape[2] >= 3:
        data = data[..., :3]
    else:
        data = np.repeat(data[..., :1], 3, axis=2)
    data = np.asarray(data, np.float32)
    bad = ~np.isfinite(data)
    if bad.any():
        raise DermisError(f"{path}: {int(bad.any(axis=2).sum())} pixels are NaN or infinite; fix or re-export the image")
    brightest = float(np.abs(data).max())
    if brightest > MAX_RADIANCE:
        raise DermisError(f"{path}: a pixel's radiance is {brightest:.3g} (more than {MAX_RADIANCE:.0e}, far past the "
                          "sun in a real capture); the image is corrupt or not in linear light")
    h, w = data.shape[:2]
    if abs(w - 2 * h) > max(1.0, _ASPECT_TOLERANCE * w):
        raise DermisError(f"{path}: {w}x{h} is not an equirectangular panorama (the width must be twice the height); "
                          "convert cube crosses or mirror balls to equirectangular first")
    return np.ascontiguousarray(np.maximum(data, 0.0))


_HDR_RESOLUTION = re.compile(rb"^[-+][YX] +(\d{1,12}) +[-+][YX] +(\d{1,12})[ \t]*\r?$", re.MULTILINE)


def _check_hdr_header(path: Path) -> None:
    """A Radiance file's resolution line, checked against dermis' pixel limit before OpenCV decodes it."""
    from ..images import check_image_header

    with open(path, "rb") as f:
        head = f.read(65536)
    match = _HDR_RESOLUTION.search(head)
    if not head.startswith(b"#?") or match is None:
        raise DermisError(f"{path}: not a readable Radiance .hdr image (no '#?' signature or resolution line)")
    check_image_header((int(match.group(2)), int(match.group(1))), path)


def _read_hdr(path: Path) -> np.ndarray:
    try:
        import cv2
    except ImportError:
        raise DermisError(f"{path}: reading .hdr images needs OpenCV: pip install opencv-python-headless") from None
    _check_hdr_header(path)
    logging = getattr(getattr(cv2, "utils", None), "logging", None)
    level = logging.getLogLevel() if logging is not None else None
    try:
        if logging is not None:  # keep OpenCV's own warning off stderr: our message says it
            logging.setLogLevel(logging.LOG_LEVEL_SILENT)
        with quiet_native_output():
            image = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    except Exception as exc:  # cv2.error, and whatever a decoder of untrusted bytes raises
        raise DermisError(f"{path}: not a readable Radiance .hdr image ({' '.join(str(exc).split())[:160]})") from None
    finally:
        if logging is not None:
            logging.setLogLevel(level)
    if image is None:
        raise DermisError(f"{path}: not a readable Radiance .hdr image")
    if image.ndim == 2:
        image = image[:, :, None]
    if image.shape[2] >= 3:
        image = image[..., 2::-1]  # OpenCV's BGR to RGB
    if not np.issubdtype(image.dtype, np.floating):
        raise DermisError(f"{path}: not a high-dynamic-range image (OpenCV read {image.dtype} pixels)")
    return np.asarray(image, np.float32)


def _halve_equirect(image: np.ndarray) -> np.ndarray:
    """2 x 2 area average, each row weighted by its solid angle (sin theta)."""
    h, w = image.shape[:2]
    weight = np.sin((np.arange(h) + 0.5) / h * np.pi)[:, None, None]
    num = (image * weight).reshape(h // 2, 2, w // 2, 2, -1).sum(axis=(1, 3))
    den = weight.reshape(h // 2, 2, 1, 1, 1).sum(axis=(1, 3)) * 2.0
    return num / den


def _blur_rows(image: np.ndarray, radii: np.ndarray) -> np.ndarray:
    """Box-blur each row i around the circle with width 2 radii[i] + 1 (rows wrap in u)."""
    h, w = image.shape[:2]
    radii = np.minimum(radii, (w - 1) // 2)
    pad = int(radii.max())
    if pad == 0:
        return image
    padded = np.concatenate([image[:, w - pad:], image, image[:, :pad]], axis=1)
    csum = np.concatenate([np.zeros((h, 1, image.shape[2])), np.cumsum(padded, axis=1)], axis=1)
    cols = np.arange(w)[None, :] + pad
    rows = np.arange(h)[:, None]
    r = radii[:, None]
    return (csum[rows, cols + r + 1] - csum[rows, cols - r]) / (2 * r + 1)[..., None]


def _sample_equirect(image: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Bilinear lookup of unit directions (..., 3); u wraps around, v clamps at the poles."""
    h, w = image.shape[:2]
    u, v = direction_to_equirect(d)
    x = u * w - 0.5
    y = np.clip(v * h - 0.5, 0.0, h - 1.0)
    x0 = np.floor(x)
    y0 = np.minimum(np.floor(y), h - 2).astype(np.int64)
    fx, fy = (x - x0)[..., None], (y - y0)[..., None]
    x0 = x0.astype(np.int64) % w
    x1 = (x0 + 1) % w
    top = image[y0, x0] * (1.0 - fx) + image[y0, x1] * fx
    bottom = image[y0 + 1, x0] * (1.0 - fx) + image[y0 + 1, x1] * fx
    return top * (1.0 - fy) + bottom * fy


def equirect_to_cube(image: np.ndarray, size: int) -> np.ndarray:
    """Resample an equirectangular image (H, W, 3) onto a cube (6, size, size, 3), float32.

    Area-averaged, not point-sampled: the image is first halved (area-weighted) until it has
    at most 2 pixels per cube texel around the equator (width <= 8 size), its rows near the poles are blurred
    along u in proportion to how much they are squeezed there, and every texel averages
    S x S bilinear samples (S = 1 to 3, so samples are no farther apart than image pixels),
    weighted by their solid angles.
    """
    image = np.asarray(image, np.float64)
    if image.ndim != 3 or image.shape[2] != 3 or image.shape[0] < 2:
        raise ValueError(f"equirect_to_cube needs an (H, W, 3) image, got shape {image.shape}")
    size = int(size)
    if size < 1:
        raise ValueError(f"cube size must be positive, got {size}")
    while image.shape[1] > 8 * size and image.shape[0] % 2 == 0 and image.shape[1] % 2 == 0 and image.shape[0] >= 4:
        image = _halve_equirect(image)
    h, w = image.shape[:2]
    s = max(1, min(3, math.ceil(w / (math.pi * size))))
    step = 2.0 / (size * s)  # angle between sub-samples at a face centre
    sin_theta = np.sin((np.arange(h) + 0.5) / h * np.pi)
    squeeze = step / (2.0 * np.pi / w * sin_theta)  # sub-sample spacing in this row's pixels
    radii = np.maximum(np.rint((squeeze - 1.0) / 2.0), 0).astype(np.int64)
    image = _blur_rows(image, radii)
    fine = size * s
    samples = _sample_equirect(image, face_directions(fine))  # (6, fine, fine, 3)
    weight = texel_solid_angles(fine)[None, :, :, None]
    num = (samples * weight).reshape(6, size, s, size, s, 3).sum(axis=(2, 4))
    den = np.broadcast_to(weight, (1, fine, fine, 1)).reshape(1, size, s, size, s, 1).sum(axis=(2, 4))
    return (num / den).astype(np.float32)


# --- the prefiltered reflection cube ---------------------------------------------------------------
# Level k's lobe: a normalised Phong lobe cos^p whose width (~ 1 / sqrt(p) radians) is this many
# of the level's own texels; the smallest levels get at least a cosine lobe (p = 1). Half a texel
# band-limits a level better than GL's 2 x 2 box mip-maps (response at the level's Nyquist
# frequency 0.29 against the box's 0.64) while blurring a mip level about as much as they did,
# so ``env_specular_blur`` keeps its meaning.
LOBE_TEXELS = 0.5
_LOBE_CUTOFF = 1e-4  # lobe values below this fraction of its peak are left out
_MIN_SOURCE = 16  # the smallest source a level is convolved from
_MIN_EVAL = 8  # levels smaller than this are evaluated at this size and area-averaged down


def lobe_exponent(level_size: int) -> float:
    """Phong exponent of a reflection level of ``level_size`` texels a side."""
    texel = (np.pi / 2.0) / level_size
    return float(max(1.0, 1.0 / (LOBE_TEXELS * texel) ** 2))


def _halve_faces(faces: np.ndarray) -> np.ndarray:
    """2 x 2 average of every face, weighted by the texels' solid angles."""
    n = faces.shape[1]
    w = texel_solid_angles(n)[None, :, :, None]
    num = (faces * w).reshape(6, n // 2, 2, n // 2, 2, -1).sum(axis=(2, 4))
    den = w.reshape(1, n // 2, 2, n // 2, 2, 1).sum(axis=(2, 4))
    return num / den


def _convolve_phong(source: np.ndarray, out_size: int, exponent: float) -> np.ndarray:
    """Radiance (6, m, m, C) convolved with a normalised cos^p lobe, at the texels of an out_size cube.

    A solid-angle-weighted sum over the source texels within the lobe's support (where it is
    above ``_LOBE_CUTOFF`` of its peak), normalised by the weights' sum.
    """
    from scipy.spatial import cKDTree

    m, channels = source.shape[1], source.shape[-1]
    src_dirs = face_directions(m).reshape(-1, 3)
    out_dirs = face_directions(out_size).reshape(-1, 3)
    cos_min = max(math.exp(math.log(_LOBE_CUTOFF) / exponent), 0.0)
    chord = math.sqrt(2.0 * (1.0 - cos_min)) + 1e-9
    pairs = cKDTree(out_dirs).sparse_distance_matrix(cKDTree(src_dirs), chord, output_type="ndarray")
    out_index, src_index = pairs["i"], pairs["j"]
    cos = np.clip(1.0 - 0.5 * pairs["v"] ** 2, 0.0, 1.0)
    omega = np.broadcast_to(texel_solid_angles(m), (6, m, m)).reshape(-1)
    weight = cos ** exponent * omega[src_index]
    count = len(out_dirs)
    total = np.bincount(out_index, weight, minlength=count)
    values = source.reshape(-1, channels)[src_index]
    result = np.stack([np.bincount(out_index, weight * values[:, c], minlength=count) for c in range(channels)], -1)
    return (result / np.maximum(total, 1e-300)[:, None]).reshape(6, out_size, out_size, channels)


def prefilter_reflection(radiance_faces: np.ndarray, levels: int | None = None) -> list[np.ndarray]:
    """The blurred, mip-mapped reflection cube: a list of (6, n_k, n_k, 3) float32, n_k = n / 2^k.

    Level 0 is the radiance itself; level k >= 1 is the radiance convolved with a normalised
    Phong lobe of exponent :func:`lobe_exponent` (n_k) (its width about half a level-k texel),
    evaluated as a solid-angle-weighted sum over the texels of the radiance area-averaged
    down to 2 n_k (the level above's size), so every level costs about the same. Levels under
    8 x 8 are evaluated at 8 x 8 (from a 16 x 16 source) and area-averaged down, so each texel
    is the blurred radiance averaged over its area and the mean radiance is kept.
    ``levels`` defaults to the full chain down to 1 x 1; n must be a power of two.
    """
    faces = np.asarray(radiance_faces, np.float64)
    n = faces.shape[1]
    if faces.ndim != 4 or faces.shape[0] != 6 or faces.shape[2] != n or n < 1 or n & (n - 1):
        raise ValueError(f"prefilter_reflection needs (6, n, n, C) faces with n a power of two, got {faces.shape}")
    full = n.bit_length()
    levels = full if levels is None else int(levels)
    if not 1 <= levels <= full:
        raise ValueError(f"a {n} x {n} cube has 1 to {full} mip levels, not {levels}")
    chain = [faces]  # area-averaged sources: chain[j] is n / 2^j a side
    while chain[-1].shape[1] > 1:
        chain.append(_halve_faces(chain[-1]))
    result = [faces.astype(np.float32)]
    for k in range(1, levels):
        size = n >> k
        # the smallest levels are evaluated finer and area-averaged down: a 1 x 1 face is the lobe's
        # average over the face, not its value at the centre, so the mean radiance is kept
        fine = max(size, min(n, _MIN_EVAL))
        source = chain[(n // max(2 * fine, min(n, _MIN_SOURCE))).bit_length() - 1]
        level = _convolve_phong(source, fine, lobe_exponent(size))
        while level.shape[1] > size:
            level = _halve_faces(level)
        result.append(level.astype(np.float32))
    return result


# --- the cubes the renderer uploads ------------------------------------------------------------------
@dataclass(frozen=True)
class EnvironmentCubes:
    """What the shader samples: float32 cube faces (6, n, n, 3), linear light."""

    irradiance: np.ndarray  # diffuse: E(n)/pi, looked up by the normal
    radiance: np.ndarray  # reflections: looked up by the reflection vector; = radiance_levels[0] when there are levels
    sh9: np.ndarray  # (9, 3), kept for tests and bakes
    source: str
    # the prefiltered reflection mip chain (prefilter_reflection); empty: the renderer box-filters ``radiance``
    radiance_levels: tuple = ()


def cubes_from_radiance(radiance_faces: np.ndarray, irradiance_size: int = 32, source: str = "",
                        prefilter: bool = True) -> EnvironmentCubes:
    """Irradiance (through SH9) and, when the size is a power of two, the prefiltered reflection levels."""
    radiance_faces = np.asarray(radiance_faces, np.float32)
    sh = project_sh9(radiance_faces)
    irradiance = irradiance_from_sh9(sh, face_directions(irradiance_size)).astype(np.float32)
    n = radiance_faces.shape[1]
    levels = tuple(prefilter_reflection(radiance_faces)) if prefilter and n & (n - 1) == 0 else ()
    return EnvironmentCubes(irradiance, levels[0] if levels else radiance_faces, sh, source, levels)


def _read_only(cubes: EnvironmentCubes) -> EnvironmentCubes:
    for array in (cubes.irradiance, cubes.radiance, cubes.sh9, *cubes.radiance_levels):
        array.flags.writeable = False
    return cubes


@lru_cache(maxsize=4)
def default_environment(size: int = 64) -> EnvironmentCubes:
    """The procedural default world, so nothing outside dermis is needed (made once per size, about 0.6 s,
    then read from the cache, dermis.disk_cache; read-only)."""
    from ..disk_cache import cached_arrays

    def build() -> dict[str, np.ndarray]:
        cubes = cubes_from_radiance(procedural_radiance(face_directions(size)), source="procedural studio")
        levels = {f"level{k}": level for k, level in enumerate(cubes.radiance_levels)}
        return {"irradiance": cubes.irradiance, "radiance": cubes.radiance, "sh9": cubes.sh9, **levels}

    arrays = cached_arrays("default-environment", {"size": int(size)}, (), build)
    levels = tuple(arrays[f"level{k}"] for k in range(len(arrays) - 3))
    return _read_only(EnvironmentCubes(arrays["irradiance"], arrays["radiance"], arrays["sh9"], "procedural studio",
                                       levels))


def rotate_equirect(image: np.ndarray, degrees: float) -> np.ndarray:
    """An equirectangular image turned ``degrees`` about the up axis (+Y): its columns rolled, so what
    lay at u lies at u + degrees / 360 (whole columns: 360 / width degrees apart)."""
    return np.roll(image, int(round(float(degrees) / 360.0 * image.shape[1])), axis=1)


def environment_from_image(path, cube_size: int = 128, irradiance_size: int = 32,
                           rotation_deg: float = 0.0) -> EnvironmentCubes:
    """The cubes of an equirectangular ``.hdr`` or ``.exr``: SH9 irradiance and prefiltered reflections;
    the image turned ``rotation_deg`` about the up axis first (:func:`rotate_equirect`)."""
    cube_size = int(cube_size)
    if cube_size < 1 or cube_size & (cube_size - 1):
        raise DermisError(f"{path}: the cube size must be a power of two, got {cube_size}")
    image = read_environment_image(path)
    if rotation_deg:
        image = rotate_equirect(image, rotation_deg)
    radiance = equirect_to_cube(image, cube_size)
    return cubes_from_radiance(radiance, irradiance_size, source=f"{path}" + (f" turned {rotation_deg:g} deg" if rotation_deg else ""))


# --- baked environment folders -------------------------------------------------------------------------
def _stack_faces(faces: np.ndarray) -> np.ndarray:
    n = faces.shape[1]
    return np.ascontiguousarray(faces, np.float32).reshape(6 * n, n, -1)


def save_environment(cubes: EnvironmentCubes, out_dir) -> Path:
    """Write a baked environment folder (layout in the module docstring); returns the folder.

    Each file is written atomically and ``environment.json`` last, so a folder whose bake was
    interrupted is refused by :func:`load_environment` rather than half-read.
    """
    from ..images import atomic_path, write_exr

    out_dir = Path(out_dir)
    if out_dir.exists() and not out_dir.is_dir():
        raise DermisError(f"{out_dir}: exists and is not a folder")
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise DermisError(f"{out_dir}: cannot create the environment folder ({exc.strerror})") from None
    levels = cubes.radiance_levels or (cubes.radiance,)
    write_exr(out_dir / "irradiance.exr", _stack_faces(cubes.irradiance), half=False)
    for k, level in enumerate(levels):
        write_exr(out_dir / f"radiance_{k}.exr", _stack_faces(level), half=False)
    meta = {
        "format": FOLDER_FORMAT,
        "version": FOLDER_VERSION,
        "source": cubes.source,
        "layout": "faces stacked vertically (6n x n) in OpenGL order +X,-X,+Y,-Y,+Z,-Z; row 0 of a face is its t = 0 edge",
        "irradiance_size": int(cubes.irradiance.shape[1]),
        "radiance_sizes": [int(level.shape[1]) for level in levels],
        "prefiltered": bool(cubes.radiance_levels),
        "sh9": np.asarray(cubes.sh9, np.float64).tolist(),
    }
    with atomic_path(out_dir / "environment.json") as tmp:
        tmp.write_text(json.dumps(meta, indent=2) + "\n")
    return out_dir


def _read_cube(path: Path, size: int) -> np.ndarray:
    from ..images import read_exr

    if kind_of(path, "environment cube") != "file":
        raise DermisError(f"{path}: missing from the environment folder; bake it again")
    data = read_exr(path)
    if data.shape[:2] != (6 * size, size) or data.shape[2] < 3:
        raise DermisError(f"{path}: expected {size}x{6 * size} pixels (six {size}x{size} faces stacked), "
                          f"got {data.shape[1]}x{data.shape[0]}; bake it again")
    faces = np.ascontiguousarray(data[..., :3], np.float32).reshape(6, size, size, 3)
    if not np.isfinite(faces).all():
        raise DermisError(f"{path}: holds NaN or infinite values; bake it again")
    if np.abs(faces).max() > MAX_RADIANCE:
        raise DermisError(f"{path}: holds radiance past {MAX_RADIANCE:.0e} (a real capture's sun is about 1e5); "
                          "bake it again")
    return faces


MAX_CUBE_SIZE = 4096  # texels on a cube face's side
MAX_SH9 = 1e6  # irradiance coefficients of real environments are far below this


def _size(value, name: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= MAX_CUBE_SIZE:
        raise ValueError(f"{name} must be a whole number of texels in [1, {MAX_CUBE_SIZE}], got {value!r:.40}")
    return value


def _read_meta(meta_path: Path) -> dict:
    """environment.json, every field checked (types, finite values, sizes a cube map can have)."""
    try:
        meta = json.loads(read_capped(meta_path, 1 << 16, "environment description"),
                          parse_constant=lambda name: float("nan"))  # Infinity/NaN are not JSON: refused below
        if not isinstance(meta, dict):
            raise ValueError("it is not a JSON object")
        if meta.get("format") != FOLDER_FORMAT:
            raise ValueError(f"format is {meta.get('format')!r:.40}, not {FOLDER_FORMAT!r}")
        version = meta.get("version", 0)
        if isinstance(version, bool) or not isinstance(version, int) or version > FOLDER_VERSION:
            raise ValueError(f"version {version!r:.40} is not one this dermis reads (up to {FOLDER_VERSION})")
        irradiance_size = _size(meta.get("irradiance_size"), "irradiance_size")
        sizes = meta.get("radiance_sizes")
        if not isinstance(sizes, list) or not 1 <= len(sizes) <= 16:
            raise ValueError("radiance_sizes must be a list of 1 to 16 sizes")
        sizes = [_size(v, "radiance_sizes") for v in sizes]
        if any(b != max(1, a // 2) for a, b in zip(sizes, sizes[1:])):
            raise ValueError(f"radiance sizes {sizes} do not halve level by level")
        sh9 = meta.get("sh9")
        if (not isinstance(sh9, list) or len(sh9) != 9
                or not all(isinstance(row, list) and len(row) == 3 for row in sh9)
                or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for row in sh9 for v in row)):
            raise ValueError("sh9 must be nine [r, g, b] rows of numbers")
        sh9 = np.asarray(sh9, np.float64)
        if not np.isfinite(sh9).all() or np.abs(sh9).max() > MAX_SH9:
            raise ValueError(f"sh9 holds NaN, infinite or absurd values (beyond {MAX_SH9:g})")
        if not isinstance(meta.get("prefiltered", True), bool):
            raise ValueError("prefiltered must be true or false")
        if not isinstance(meta.get("source", ""), str):
            raise ValueError("source must be text")
    except (ValueError, OverflowError, RecursionError) as exc:  # json.JSONDecodeError is a ValueError
        raise DermisError(f"{meta_path}: not a valid environment description ({' '.join(str(exc).split())[:160]}); "
                          "bake it again") from None
    meta.update(irradiance_size=irradiance_size, radiance_sizes=sizes, sh9=sh9)
    return meta


def _load_folder(folder: Path) -> EnvironmentCubes:
    meta_path = folder / "environment.json"
    if kind_of(meta_path, "environment description") != "file":
        raise DermisError(f"{folder}: not a baked environment folder (no environment.json); "
                          "bake one with `dermis bake environment` or give an .hdr/.exr")
    meta = _read_meta(meta_path)
    irradiance_size, sizes, sh9 = meta["irradiance_size"], meta["radiance_sizes"], meta["sh9"]
    irradiance = _read_cube(folder / "irradiance.exr", irradiance_size)
    levels = tuple(_read_cube(folder / f"radiance_{k}.exr", size) for k, size in enumerate(sizes))
    prefiltered = bool(meta.get("prefiltered", len(levels) > 1))
    return EnvironmentCubes(irradiance, levels[0], sh9, str(meta.get("source", folder)), levels if prefiltered else ())


def load_environment(path, cube_size: int = 128, irradiance_size: int = 32) -> EnvironmentCubes:
    """A baked environment folder, or an equirectangular ``.hdr``/``.exr`` (baked here with these sizes)."""
    path = Path(path)
    found = kind_of(path, "environment")
    if found == "dir":
        return _load_folder(path)
    if path.suffix.lower() in IMAGE_SUFFIXES and found == "file":
        # baked once per image content and sizes, then read from the cache (disk_cache.py)
        from ..disk_cache import cache_dir, cache_key

        folder = cache_dir() / f"environment-{cache_key('environment', {'cube': cube_size, 'irr': irradiance_size}, [path])[:32]}"
        if (folder / "environment.json").is_file():
            try:
                return _load_folder(folder)
            except DermisError:
                pass  # a damaged entry is baked again
        cubes = environment_from_image(path, cube_size, irradiance_size)
        try:
            save_environment(cubes, folder)
        except (OSError, DermisError):
            pass  # a read-only cache only costs time
        return cubes
    if path.suffix.lower() in IMAGE_SUFFIXES:
        return environment_from_image(path, cube_size, irradiance_size)  # raises the missing-file error
    if found == "missing":
        raise DermisError(f"{path}: environment not found (give a baked environment folder or an .hdr/.exr image)")
    raise DermisError(f"{path}: not an environment; give a baked environment folder or an equirectangular .hdr/.exr")
