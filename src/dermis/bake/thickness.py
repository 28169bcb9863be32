"""Local thickness baked in texture space: how far light entering a texel travels to leave again.

From every covered texel, rays go *into* the surface, in a cone around the inward
normal, and the distance to the first surface they meet on the far side is
averaged. Thin parts (ear flaps, nose wings) get a few millimetres; a ray that
leaves through an opening (a bust's open neck) and hits nothing counts as the
bounding-box diagonal. Embree ray casting (see :mod:`dermis.bake.ao`); no GL.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from .ao import MeshRays, cast_texel_rays
from .uv_raster import TexelSurface, dilate, rasterize_uv

# Half-angle of the cone of inward rays, around the inward normal.
CONE_HALF_ANGLE_DEG = 30.0
# Texels the map is dilated past the UV islands' borders.
THICKNESS_DILATION = 8


def uniform_cone(half_angle_deg: float):
    """Directions uniformly distributed over a cone's solid angle around ``n``."""
    cos_max = np.cos(np.radians(half_angle_deg))

    def directions(n, t, s, u1, u2):
        z = 1.0 - u1 * (1.0 - cos_max)
        r = np.sqrt(np.maximum(0.0, 1.0 - z * z))
        phi = 2.0 * np.pi * u2
        x, y = r * np.cos(phi), r * np.sin(phi)
        return x[..., None] * t[:, None, :] + y[..., None] * s[:, None, :] + z[..., None] * n[:, None, :]

    return directions


def thickness_at_texels(surface: TexelSurface, caster: MeshRays, rays: int, seed: int, progress=None) -> np.ndarray:
    """Mean inward exit distance for every covered texel (mesh units), misses = diagonal."""
    return cast_texel_rays(
        surface, caster, rays, seed, uniform_cone(CONE_HALF_ANGLE_DEG), inward=True,
        reduce=lambda distance: np.minimum(distance, caster.diagonal).mean(axis=1),
        progress=progress, until_exit=True,
    )


def bake_thickness(
    mesh,
    size: int = 1024,
    rays: int = 16,
    seed: int = 0,
    progress: Callable[[float], None] | None = None,
) -> np.ndarray:
    """Thickness of ``mesh`` in mesh units as a (size, size) float32 map.

    ``rays`` rays per texel in a cone (half-angle ``CONE_HALF_ANGLE_DEG``) around the
    inward normal; each contributes its distance to the first hit, or the bounding-box
    diagonal when it hits nothing. Deterministic for a ``seed``; ``progress(fraction)``
    after every chunk of rays. Dilated ``THICKNESS_DILATION`` texels past the UV
    islands; texels further out hold the diagonal (thick: no translucency).
    """
    surface = rasterize_uv(mesh, size)
    caster = MeshRays(mesh)
    thickness = np.full((surface.size, surface.size), caster.diagonal, np.float32)
    if surface.mask.any():
        thickness[surface.mask] = thickness_at_texels(surface, caster, rays, seed, progress)
    elif progress is not None:
        progress(1.0)
    return dilate(thickness, surface.mask, THICKNESS_DILATION)
