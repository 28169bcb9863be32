"""Map images to GL textures: sRGB decoding in hardware, mipmaps, anisotropic filtering."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import DermisError
from ..images import srgb_to_linear, to_unit_float
from .mipmaps import CPU_MIP_LIMIT, mip_chain
from ..scene.maps import MAP_KINDS, SRGB, MapImage

GL_SRGB8 = 0x8C41
GL_SRGB8_ALPHA8 = 0x8C43
SOFTWARE_RASTERIZERS = ("llvmpipe", "softpipe", "swrast", "lavapipe")


def is_software_rasterizer(renderer_name: str) -> bool:
    return any(name in renderer_name.lower() for name in SOFTWARE_RASTERIZERS)


def default_anisotropy(renderer_name: str) -> float:
    """16x on GPUs; 1x on software rasterisers, where it triples the cost of every frame."""
    return 1.0 if is_software_rasterizer(renderer_name) else 16.0


def build_mipmaps(texture, data: np.ndarray | None = None, srgb: bool = False) -> None:
    """A 2D texture's mipmaps: GL's own, or, for a small texture on a software rasteriser, the chain NumPy
    makes of its level-0 texels (render.mipmaps): ``data``, or read back from an 8-bit RGBA texture
    drawn on the GPU (a map pack)."""
    ctx = texture.ctx
    if max(texture.size) <= CPU_MIP_LIMIT and is_software_rasterizer(ctx.info["GL_RENDERER"]):
        if data is None and texture.components == 4 and texture.dtype == "f1":
            w, h = texture.size
            data = np.frombuffer(texture.read(), np.uint8).reshape(h, w, 4)
        if data is not None and _upload_levels(ctx, texture, mip_chain(data, srgb)):
            return
    texture.build_mipmaps()


def _finish(texture, mipmaps: bool = True, anisotropy: float = 1.0, data: np.ndarray | None = None, srgb=False):
    """Mipmaps (from ``data``, the level-0 texels, where :func:`build_mipmaps` can), filtering, wrapping."""
    if mipmaps:
        build_mipmaps(texture, data, srgb)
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
            texture = ctx.texture((w, h), c, data.tobytes(), alignment=1, internal_format=fmt)
            return _finish(texture, anisotropy=anisotropy, data=data, srgb=True)
        if image.color_space == SRGB:  # grey sRGB: decode on the CPU, keep the precision in half floats
            linear = srgb_to_linear(to_unit_float(data)).astype(np.float16)
            return _finish(ctx.texture((w, h), c, linear.tobytes(), dtype="f2", alignment=1), anisotropy=anisotropy,
                           data=linear)
        return _finish(ctx.texture((w, h), c, data.tobytes(), alignment=1), anisotropy=anisotropy, data=data)
    values = to_unit_float(data)
    if image.color_space == SRGB:
        values = srgb_to_linear(values)
    values = np.ascontiguousarray(values, np.float32)
    return _finish(ctx.texture((w, h), c, values.tobytes(), dtype="f4", alignment=1), anisotropy=anisotropy,
                   data=values)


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


GL_TEXTURE_2D, GL_TEXTURE_CUBE_MAP_POSITIVE_X = 0x0DE1, 0x8515
GL_UNPACK_ALIGNMENT, GL_TEXTURE_INTERNAL_FORMAT = 0x0CF5, 0x1003
GL_RGB, GL_FLOAT, GL_RGB32F = 0x1907, 0x1406, 0x8815
GL_TEXTURE_CUBE_MAP, GL_TEXTURE_MAX_LEVEL = 0x8513, 0x813D
GL_FORMATS = {1: 0x1903, 2: 0x8227, 3: GL_RGB, 4: 0x1908}  # GL_RED, GL_RG, GL_RGB, GL_RGBA
GL_TYPES = {np.dtype(np.uint8): 0x1401, np.dtype(np.float16): 0x140B, np.dtype(np.float32): GL_FLOAT}
_gl_entry_points = None


@dataclass(frozen=True)
class _GL:
    sub_image: object  # glTexSubImage2D
    image: object  # glTexImage2D
    store: object  # glPixelStorei
    level_parameter: object  # glGetTexLevelParameteriv
    tex_parameter: object  # glTexParameteri


def _gl_upload_functions() -> _GL | None:
    """glTexSubImage2D, glTexImage2D, glPixelStorei, glGetTexLevelParameteriv and glTexParameteri from
    the system GL library, or None where it cannot be loaded.

    moderngl 5.13 writes level 0 only (``TextureCube.write(face, data, viewport, alignment)``, and a
    2D texture's levels need storage that only glGenerateMipmap allocates), so the other levels go
    through GL itself. All are GL 1.1 entry points, exported by the GL library (libOpenGL/libGL
    through glvnd, opengl32.dll, OpenGL.framework), which dispatch to the thread's current context:
    the one moderngl made current.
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
        c_uint, c_int, pointer = ctypes.c_uint, ctypes.c_int, ctypes.c_void_p
        for name in names:
            try:
                lib = loader(name)
                gl = _GL(lib.glTexSubImage2D, lib.glTexImage2D, lib.glPixelStorei, lib.glGetTexLevelParameteriv,
                         lib.glTexParameteri)
            except (OSError, AttributeError):
                continue
            for function in (gl.sub_image, gl.image, gl.store, gl.level_parameter, gl.tex_parameter):
                function.restype = None
            gl.sub_image.argtypes = [c_uint, c_int, c_int, c_int, c_int, c_int, c_uint, c_uint, pointer]
            gl.image.argtypes = [c_uint, c_int, c_int, c_int, c_int, c_int, c_uint, c_uint, pointer]
            gl.store.argtypes = [c_uint, c_int]
            gl.tex_parameter.argtypes = [c_uint, c_uint, c_int]
            gl.level_parameter.argtypes = [c_uint, c_int, c_uint, ctypes.POINTER(c_int)]
            _gl_entry_points = gl
            break
    return _gl_entry_points or None


def _upload_levels(ctx, texture, levels) -> bool:
    """Give a 2D texture (level 0 written) its mip ``levels`` 1.. through GL; False where GL's library
    cannot be reached or refuses them (the caller builds GL's own mipmaps instead)."""
    import ctypes

    gl = _gl_upload_functions()
    if gl is None:
        return False
    ctx.error  # noqa: B018  (reading it clears an earlier, unrelated error)
    texture.use(location=0)  # binds it to GL_TEXTURE_2D on unit 0
    internal = ctypes.c_int(0)
    gl.level_parameter(GL_TEXTURE_2D, 0, GL_TEXTURE_INTERNAL_FORMAT, ctypes.byref(internal))
    gl.store(GL_UNPACK_ALIGNMENT, 1)
    for k, level in enumerate(levels, start=1):
        level = np.ascontiguousarray(level)
        h, w, c = level.shape
        gl.image(GL_TEXTURE_2D, k, internal.value, w, h, 0, GL_FORMATS[c], GL_TYPES[level.dtype], level.ctypes.data)
    if ctx.error != "GL_NO_ERROR":
        return False
    texture.filter = (ctx.LINEAR_MIPMAP_LINEAR, ctx.LINEAR)
    return True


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
    gl = _gl_upload_functions() if len(levels) > 1 else None
    if gl is None:
        texture.build_mipmaps(0, len(levels) - 1)
        if len(levels) > 1:
            import warnings

            warnings.warn("no GL library to upload prefiltered reflection levels through; using GL's box mip-maps",
                          RuntimeWarning, stacklevel=2)
        return texture
    # each level given as it is (glTexImage2D allocates it: glGenerateMipmap would cost llvmpipe a
    # blit shader's compilation, render.mipmaps), none sampled past the last (GL_TEXTURE_MAX_LEVEL)
    ctx.error  # noqa: B018  (reading it clears an earlier, unrelated error)
    texture.use(location=0)  # binds it to GL_TEXTURE_CUBE_MAP on unit 0
    gl.store(GL_UNPACK_ALIGNMENT, 1)
    gl.tex_parameter(GL_TEXTURE_CUBE_MAP, GL_TEXTURE_MAX_LEVEL, len(levels) - 1)
    for k, level in enumerate(levels[1:], start=1):
        size = level.shape[1]
        for face in range(6):
            data = np.ascontiguousarray(level[face])
            gl.image(GL_TEXTURE_CUBE_MAP_POSITIVE_X + face, k, GL_RGB32F, size, size, 0, GL_RGB, GL_FLOAT,
                     data.ctypes.data)
    error = ctx.error
    if error != "GL_NO_ERROR":
        texture.release()
        raise RuntimeError(f"uploading the reflection cube's levels failed: {error}")
    texture.filter = (ctx.LINEAR_MIPMAP_LINEAR, ctx.LINEAR)
    return texture
