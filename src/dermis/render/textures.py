"""Map images to GL textures: sRGB decoding in hardware, mipmaps, anisotropic filtering."""

from __future__ import annotations

import numpy as np

from ..images import srgb_to_linear, to_unit_float
from ..scene.maps import MAP_KINDS, SRGB, MapImage

GL_SRGB8 = 0x8C41
GL_SRGB8_ALPHA8 = 0x8C43
SOFTWARE_RASTERIZERS = ("llvmpipe", "softpipe", "swrast", "lavapipe")


def default_anisotropy(renderer_name: str) -> float:
    """16x on GPUs; 1x on software rasterisers, where it triples the cost of every frame."""
    return 1.0 if any(name in renderer_name.lower() for name in SOFTWARE_RASTERIZERS) else 16.0


def sampler_name(kind: str) -> str:
    """GLSL sampler uniform of a map kind: ``normal-blurred`` -> ``t_normal_blurred``."""
    return "t_" + kind.replace("-", "_")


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
