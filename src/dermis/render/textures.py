"""Map images to GL textures: sRGB decoding in hardware, mipmaps, anisotropic filtering."""

from __future__ import annotations

import numpy as np

from ..errors import DermisError
from ..images import srgb_to_linear, to_unit_float
from ..scene.maps import MAP_KINDS, SRGB, MapImage

GL_SRGB8 = 0x8C41
GL_SRGB8_ALPHA8 = 0x8C43
SOFTWARE_RASTERIZERS = ("llvmpipe", "softpipe", "swrast", "lavapipe")


def default_anisotropy(renderer_name: str) -> float:
    """16x on GPUs; 1x on software rasterisers, where it triples the cost of every frame."""
    return 1.0 if any(name in renderer_name.lower() for name in SOFTWARE_RASTERIZERS) else 16.0


def _finish(texture, mipmaps: bool = True, anisotropy: float = 1.0):
    if mipmaps:
        texture.build_mipmaps()
        texture.anisotropy = anisotropy
    texture.repeat_x = texture.repeat_y = True
    return texture


def upload_map(ctx, image: MapImage, anisotropy: float = 1.0):
    """One map as a texture; 8-bit sRGB maps keep 8 bits and decode in the sampler."""
    data = image.data
    h, w, c = data.shape
    limit = int(ctx.info.get("GL_MAX_TEXTURE_SIZE", 16384))
    if max(w, h) > limit:
        raise DermisError(f"{image.source}: the '{image.kind}' map is {w}x{h}, larger than this OpenGL's largest "
                          f"texture ({limit}); resize it to {limit} or less")
    if data.dtype == np.uint8:
        if image.color_space == SRGB and c in (3, 4):
            fmt = GL_SRGB8 if c == 3 else GL_SRGB8_ALPHA8
            return _finish(ctx.texture((w, h), c, data.tobytes(), alignment=1, internal_format=fmt), anisotropy=anisotropy)
        if image.color_space == SRGB:  # grey sRGB: decode on the CPU, keep the precision in half floats
            linear = srgb_to_linear(to_unit_float(data)).astype(np.float16)
            return _finish(ctx.texture((w, h), c, linear.tobytes(), dtype="f2", alignment=1), anisotropy=anisotropy)
        return _finish(ctx.texture((w, h), c, data.tobytes(), alignment=1), anisotropy=anisotropy)
    values = to_unit_float(data)
    if image.color_space == SRGB:
        values = srgb_to_linear(values)
    return _finish(ctx.texture((w, h), c, np.ascontiguousarray(values, np.float32).tobytes(), dtype="f4", alignment=1),
                   anisotropy=anisotropy)


def neutral_texture(ctx, kind: str):
    """A 1x1 linear texture holding the kind's neutral value, for maps a scene lacks."""
    value = np.asarray(MAP_KINDS[kind].neutral, np.float32)
    return _finish(ctx.texture((1, 1), len(value), value.tobytes(), dtype="f4"), mipmaps=False)


def upload_cube(ctx, faces: np.ndarray, mipmaps: bool):
    """A float cube map from (6, n, n, 3) faces in OpenGL's face order, rows from t = 0."""
    n = faces.shape[1]
    texture = ctx.texture_cube((n, n), 3, np.ascontiguousarray(faces, np.float32).tobytes(), dtype="f4")
    if mipmaps:
        texture.build_mipmaps()
    else:
        texture.filter = (ctx.LINEAR, ctx.LINEAR)
    return texture


GL_TEXTURE_CUBE_MAP_POSITIVE_X = 0x8515
GL_UNPACK_ALIGNMENT = 0x0CF5
GL_RGB, GL_FLOAT = 0x1907, 0x1406
_gl_entry_points = None


def _gl_upload_functions():
    """glTexSubImage2D and glPixelStorei from the system GL library, or None where it cannot be loaded.

    moderngl 5.13's ``TextureCube.write(face, data, viewport, alignment)`` writes level 0 only, so
    the prefiltered levels go through GL itself. Both are GL 1.1 entry points, exported by the
    GL library (libOpenGL/libGL through glvnd, opengl32.dll, OpenGL.framework), which dispatch
    to the thread's current context: the one moderngl made current.
    """
    global _gl_entry_points
    if _gl_entry_points is None:
        import ctypes
        import ctypes.util
        import sys

        if sys.platform.startswith("win"):
            names, loader = ["opengl32"], ctypes.WinDLL
        elif sys.platform == "darwin":
            names, loader = ["/System/Library/Frameworks/OpenGL.framework/OpenGL"], ctypes.CDLL
        else:
            names = [n for n in (ctypes.util.find_library("OpenGL"), ctypes.util.find_library("GL"),
                                 "libOpenGL.so.0", "libGL.so.1") if n]
            loader = ctypes.CDLL
        _gl_entry_points = False
        for name in names:
            try:
                lib = loader(name)
                sub_image, store = lib.glTexSubImage2D, lib.glPixelStorei
            except (OSError, AttributeError):
                continue
            c_uint, c_int = ctypes.c_uint, ctypes.c_int
            sub_image.restype = store.restype = None
            sub_image.argtypes = [c_uint, c_int, c_int, c_int, c_int, c_int, c_uint, c_uint, ctypes.c_void_p]
            store.argtypes = [c_uint, c_int]
            _gl_entry_points = (sub_image, store)
            break
    return _gl_entry_points or None


def upload_cube_levels(ctx, levels):
    """A float cube map whose mip levels are the given (6, n_k, n_k, 3) arrays, n_k = max(1, n // 2^k).

    For prefiltered reflections (bake.environment.prefilter_reflection): level k is sampled by
    ``textureLod(cube, R, k)`` instead of GL's box-filtered mip-maps. Levels past the last one given
    are not sampled (GL_TEXTURE_MAX_LEVEL). Where the GL library cannot be loaded, a warning says so
    and GL's own mip-maps of level 0 are used.
    """
    levels = [np.ascontiguousarray(level, np.float32) for level in levels]
    n = levels[0].shape[1]
    for k, level in enumerate(levels):
        size = max(1, n >> k)
        if level.shape != (6, size, size, 3):
            raise ValueError(f"cube level {k} must be (6, {size}, {size}, 3), got {level.shape}")
    texture = ctx.texture_cube((n, n), 3, levels[0].tobytes(), dtype="f4")
    texture.build_mipmaps(0, len(levels) - 1)  # allocates levels 1.. and sets trilinear filtering
    if len(levels) == 1:
        return texture
    functions = _gl_upload_functions()
    if functions is None:
        import warnings

        warnings.warn("no GL library to upload prefiltered reflection levels through; using GL's box mip-maps",
                      RuntimeWarning, stacklevel=2)
        return texture
    sub_image, store = functions
    ctx.error  # noqa: B018  (reading it clears an earlier, unrelated error)
    texture.use(location=0)  # binds it to GL_TEXTURE_CUBE_MAP on unit 0
    store(GL_UNPACK_ALIGNMENT, 1)
    for k, level in enumerate(levels[1:], start=1):
        size = level.shape[1]
        for face in range(6):
            data = np.ascontiguousarray(level[face])
            sub_image(GL_TEXTURE_CUBE_MAP_POSITIVE_X + face, k, 0, 0, size, size, GL_RGB, GL_FLOAT, data.ctypes.data)
    error = ctx.error
    if error != "GL_NO_ERROR":
        texture.release()
        raise RuntimeError(f"uploading the reflection cube's levels failed: {error}")
    return texture
