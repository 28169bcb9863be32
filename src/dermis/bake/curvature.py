"""Surface curvature per vertex, in 1/mm, for the pre-integrated skin diffuse [Penner & Borshukov 2011].

The shader can take curvature from how fast the interpolated normal turns on screen, but that is noisy
along silhouettes and changes with the view; a baked map is the mesh's own. Per vertex, the curvature
is the mean over its edges of |n_j - n_i| / |p_j - p_i| (how far the normal turns per distance, the
same quantity the screen estimate takes), positions welded across UV seams so both sides agree, then
smoothed over the one-ring a few times (a scan's normals are noisy at the scale of its triangles), and
converted to 1/mm with the scene's units. The map stores curvature / MAX_CURVATURE_PER_MM (linear).
"""

from __future__ import annotations

import numpy as np

from ..optics.pre_integrated import MAX_CURVATURE_PER_MM
from .uv_raster import dilate, interpolate, rasterize_uv


def vertex_curvature_per_mm(mesh, units_per_meter: float, smoothing: int = 3) -> np.ndarray:
    """Curvature (1/mm) at every vertex of ``mesh``; see the module's doc."""
    positions = np.asarray(mesh.positions, np.float64)
    normals = np.asarray(mesh.normals, np.float64)
    _, weld = np.unique(np.round(positions, 6), axis=0, return_inverse=True)
    weld = weld.reshape(-1)
    count = int(weld.max()) + 1
    p = np.zeros((count, 3))
    n = np.zeros((count, 3))
    np.add.at(p, weld, positions)
    np.add.at(n, weld, normals)
    copies = np.bincount(weld, minlength=count)[:, None]
    p /= copies
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)
    tri = weld[np.asarray(mesh.indices, np.int64)]
    edges = np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]])
    edges = np.unique(np.sort(edges, axis=1), axis=0)
    edges = edges[edges[:, 0] != edges[:, 1]]
    a, b = edges[:, 0], edges[:, 1]
    length = np.linalg.norm(p[b] - p[a], axis=1)
    k = np.linalg.norm(n[b] - n[a], axis=1) / np.maximum(length, 1e-12)
    total = np.zeros(count)
    degree = np.zeros(count)
    for end in (a, b):
        np.add.at(total, end, k)
        np.add.at(degree, end, 1.0)
    curvature = total / np.maximum(degree, 1.0)
    for _ in range(int(smoothing)):  # one-ring average, the vertex itself included
        ring = curvature.copy()
        for x, y in ((a, b), (b, a)):
            np.add.at(ring, x, curvature[y])
        curvature = ring / (degree + 1.0)
    return (curvature * units_per_meter / 1000.0)[weld]


def bake_curvature(mesh, units_per_meter: float, size: int = 1024, dilation: int = 8) -> np.ndarray:
    """The (size, size) curvature map of ``mesh`` in [0, 1] (x MAX_CURVATURE_PER_MM = 1/mm), dilated."""
    surface = rasterize_uv(mesh, size)
    per_vertex = vertex_curvature_per_mm(mesh, units_per_meter) / MAX_CURVATURE_PER_MM
    texels = interpolate(surface, mesh, np.clip(per_vertex, 0.0, 1.0))
    return dilate(texels, surface.mask, dilation)
