"""Texture space: which surface point every texel of a map covers.

Bakes (ambient occlusion, thickness, masks) are computed per texel, at the 3D
point the texel is wrapped onto. :func:`rasterize_uv` finds that point by
rasterising each triangle's UV footprint with barycentric coordinates, and
:func:`dilate` pushes the baked values a few texels past the UV islands' borders
so bilinear filtering and mip-maps never pull in the empty background.

UVs use dermis' convention (origin at the top-left of the image): texel row ``i``,
column ``j`` of a ``size`` x ``size`` map has its centre at
``uv = ((j + 0.5) / size, (i + 0.5) / size)``. A texel belongs to a triangle when
its centre lies inside the triangle's UV footprint (edges included, so texels on
an edge shared by two triangles take either). numpy only; no GL.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# Candidate (triangle, texel) pairs tested at once: bounds the temporary arrays (~100 MB).
_PAIRS_PER_BATCH = 1 << 21
# Barycentric slack so texel centres exactly on an edge are not lost to rounding.
_EDGE_EPS = 1e-6


@dataclass(frozen=True)
class TexelSurface:
    """The surface point under every texel of a (H, W) map.

    ``mask``: texels some triangle covers. ``positions``/``normals``: the covered
    point and its interpolated, unit-length normal (zeros where uncovered).
    ``triangle``: the index of the covering triangle, -1 where uncovered.
    """

    mask: np.ndarray  # (H, W) bool
    positions: np.ndarray  # (H, W, 3) float32
    normals: np.ndarray  # (H, W, 3) float32
    triangle: np.ndarray  # (H, W) int32
    weights: np.ndarray | None = None  # (H, W, 3) barycentric weights of the triangle's corners (0 uncovered)

    @property
    def size(self) -> int:
        return int(self.mask.shape[0])


def _candidate_pairs(x0, x1, y0, y1, triangles):
    """Every (triangle, row, column) whose texel centre lies in the triangle's bounding box."""
    width = (x1 - x0 + 1)[triangles]
    counts = width * (y1 - y0 + 1)[triangles]
    starts = np.repeat(np.cumsum(counts) - counts, counts)
    local = np.arange(int(counts.sum()), dtype=np.int64) - starts
    w = np.repeat(width, counts)
    tri = np.repeat(triangles, counts)
    return tri, y0[tri] + local // w, x0[tri] + local % w


def rasterize_uv(mesh, size: int) -> TexelSurface:
    """Find, for every texel of a ``size`` x ``size`` map, the point of ``mesh`` it covers.

    ``mesh`` is a :class:`dermis.scene.mesh.Mesh` (top-left UV origin). UVs outside
    [0, 1] are clipped (no wrapping); triangles with a zero UV area cover nothing.
    Vectorised: the candidate texels of all triangles' bounding boxes are tested in
    large batches.
    """
    size = int(size)
    if size < 1:
        raise ValueError(f"size must be at least 1 texel; got {size}")
    indices = np.asarray(mesh.indices, np.int64)
    # Triangle corners in texel coordinates: texel (i, j)'s centre is at (x, y) = (j, i).
    corners = np.asarray(mesh.uvs, np.float64)[indices] * size - 0.5  # (M, 3, 2)
    ax, ay = corners[:, 0, 0], corners[:, 0, 1]
    bx, by = corners[:, 1, 0], corners[:, 1, 1]
    cx, cy = corners[:, 2, 0], corners[:, 2, 1]
    area = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)  # twice the signed UV area, in texels

    lo = corners.min(axis=1)
    hi = corners.max(axis=1)
    x0 = np.clip(np.ceil(lo[:, 0] - 1e-9), 0, size).astype(np.int64)
    y0 = np.clip(np.ceil(lo[:, 1] - 1e-9), 0, size).astype(np.int64)
    x1 = np.clip(np.floor(hi[:, 0] + 1e-9), -1, size - 1).astype(np.int64)
    y1 = np.clip(np.floor(hi[:, 1] + 1e-9), -1, size - 1).astype(np.int64)
    live = (np.abs(area) > 1e-12) & (x1 >= x0) & (y1 >= y0)
    order = np.flatnonzero(live)

    mask = np.zeros((size, size), bool)
    triangle = np.full((size, size), -1, np.int32)
    bary = np.zeros((size, size, 3), np.float64)

    counts = (x1 - x0 + 1)[order] * (y1 - y0 + 1)[order]
    group = (np.cumsum(counts) - counts) // _PAIRS_PER_BATCH  # contiguous batches of about equal work
    splits = np.flatnonzero(np.diff(group)) + 1
    for batch in np.split(order, splits):
        if len(batch) == 0:
            continue
        tri, row, col = _candidate_pairs(x0, x1, y0, y1, batch)
        px, py = col.astype(np.float64), row.astype(np.float64)
        inv = 1.0 / area[tri]
        # Barycentric coordinates from edge functions, normalised by the area (sign-independent).
        w0 = ((bx[tri] - px) * (cy[tri] - py) - (by[tri] - py) * (cx[tri] - px)) * inv
        w1 = ((cx[tri] - px) * (ay[tri] - py) - (cy[tri] - py) * (ax[tri] - px)) * inv
        w2 = 1.0 - w0 - w1
        inside = (w0 >= -_EDGE_EPS) & (w1 >= -_EDGE_EPS) & (w2 >= -_EDGE_EPS)
        row, col, tri = row[inside], col[inside], tri[inside]
        mask[row, col] = True
        triangle[row, col] = tri
        bary[row, col] = np.clip(np.stack([w0[inside], w1[inside], w2[inside]], axis=1), 0.0, 1.0)

    positions = np.zeros((size, size, 3), np.float32)
    normals = np.zeros((size, size, 3), np.float32)
    if mask.any():
        tri = triangle[mask]
        w = bary[mask]
        w /= w.sum(axis=1, keepdims=True)
        bary[mask] = w
        corners_idx = indices[tri]  # (K, 3)
        p = np.asarray(mesh.positions, np.float64)
        n = np.asarray(mesh.normals, np.float64)
        positions[mask] = np.einsum("kc,kcd->kd", w, p[corners_idx])
        nrm = np.einsum("kc,kcd->kd", w, n[corners_idx])
        length = np.linalg.norm(nrm, axis=1, keepdims=True)
        # Where the corner normals cancel out, fall back to the face normal.
        face = np.cross(p[corners_idx[:, 1]] - p[corners_idx[:, 0]], p[corners_idx[:, 2]] - p[corners_idx[:, 0]])
        face /= np.maximum(np.linalg.norm(face, axis=1, keepdims=True), 1e-30)
        normals[mask] = np.where(length > 1e-8, nrm / np.maximum(length, 1e-30), face)
    return TexelSurface(mask, positions, normals, triangle, bary.astype(np.float32))


def interpolate(surface: TexelSurface, mesh, values: np.ndarray) -> np.ndarray:
    """A per-vertex quantity (N,) of ``mesh`` at every covered texel, barycentrically; 0 elsewhere."""
    out = np.zeros(surface.mask.shape, np.float32)
    if surface.mask.any():
        corners = np.asarray(mesh.indices, np.int64)[surface.triangle[surface.mask]]
        out[surface.mask] = (np.asarray(values, np.float64)[corners] * surface.weights[surface.mask]).sum(axis=1)
    return out


def dilate(image: np.ndarray, mask: np.ndarray, pixels: int) -> np.ndarray:
    """Fill uncovered texels up to ``pixels`` from a covered one with the nearest covered value.

    ``image`` is (H, W) or (H, W, C); ``mask`` (H, W) marks the covered texels, which
    are returned unchanged. Texels further than ``pixels`` (Euclidean, in texels) from
    every covered texel keep their value. Returns a new array of ``image``'s dtype.
    """
    from scipy.ndimage import distance_transform_edt

    image = np.asarray(image)
    mask = np.asarray(mask, bool)
    if mask.shape != image.shape[:2]:
        raise ValueError(f"mask shape {mask.shape} does not match the image's {image.shape[:2]}")
    out = image.copy()
    if pixels <= 0 or not mask.any() or mask.all():
        return out
    distance, (rows, cols) = distance_transform_edt(~mask, return_indices=True)
    fill = (~mask) & (distance <= pixels)
    out[fill] = image[rows[fill], cols[fill]]
    return out
