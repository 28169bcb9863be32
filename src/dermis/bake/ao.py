"""Ambient occlusion baked in texture space by casting rays against the mesh (Embree).

For every covered texel (:func:`dermis.bake.uv_raster.rasterize_uv`) rays leave the
surface point over a cosine-weighted hemisphere around the interpolated normal;
the fraction that escapes is the texel's AO (1 = open sky, 0 = fully occluded).
Because the cosine weighting is in the sampling, the plain fraction *is* the
cosine-weighted visibility that the ``ao`` map of §4 means.

Rays are traced with Embree through trimesh's ``RayMeshIntersector`` (the
``embreex`` package). This module also holds the small ray-casting helpers the
thickness and mask bakes share. numpy/scipy only; no GL.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from .uv_raster import TexelSurface, dilate, rasterize_uv

# Rays start this far off the surface, as a fraction of the bounding-box diagonal.
RAY_EPSILON = 2e-4
# AO ignores occluders further than this fraction of the bounding-box diagonal.
AO_MAX_DISTANCE = 0.25
# Rays per Embree call: bounds memory (a few hundred bytes per ray).
RAYS_PER_CHUNK = 1 << 19

_GOLDEN = 0.6180339887498949


class MeshRays:
    """One mesh in Embree, with the face data bakes need beside the hits."""

    def __init__(self, mesh):
        import trimesh
        from trimesh.ray.ray_pyembree import RayMeshIntersector

        positions = np.asarray(mesh.positions, np.float64)
        faces = np.asarray(mesh.indices, np.int64)
        shape = trimesh.Trimesh(vertices=positions, faces=faces, process=False, validate=False)
        self.intersector = RayMeshIntersector(shape)
        corners = positions[faces]
        face = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
        face /= np.maximum(np.linalg.norm(face, axis=1, keepdims=True), 1e-30)
        # Outward, whatever the winding: on the side of the face's vertex normals.
        outward = np.asarray(mesh.normals, np.float64)[faces].sum(axis=1)
        self.face_normals = np.where(np.einsum("ij,ij->i", face, outward)[:, None] < 0.0, -face, face)
        self.face_points = corners[:, 0]
        self.face_centres = corners.mean(axis=1)
        lo, hi = positions.min(axis=0), positions.max(axis=0)
        self.diagonal = float(np.linalg.norm(hi - lo))

    def first_hit(self, origins: np.ndarray, directions: np.ndarray) -> np.ndarray:
        """Distance along each (unit) ray to the first triangle it hits; inf where none."""
        return self._first_hit(origins, directions)[0]

    def _first_hit(self, origins, directions):
        tri = self.intersector.intersects_first(origins, directions)
        distance = np.full(len(origins), np.inf)
        hit = tri >= 0
        if hit.any():
            t = tri[hit]
            n = self.face_normals[t]
            o, d = origins[hit], directions[hit]
            denom = np.einsum("ij,ij->i", d, n)
            along = np.einsum("ij,ij->i", self.face_points[t] - o, n)
            grazing = np.abs(denom) < 1e-9
            exact = along / np.where(grazing, 1.0, denom)
            rough = np.linalg.norm(self.face_centres[t] - o, axis=1)  # near-parallel hits: about right
            distance[hit] = np.maximum(np.where(grazing, rough, exact), 0.0)
        return distance, tri

    def exit_distance(self, origins: np.ndarray, directions: np.ndarray, step: float, layers: int = 8) -> np.ndarray:
        """Distance along rays that start *inside* the surface to where they leave it; inf where never.

        Hits are counted by the side they strike: entering another shell (an ear sunk
        into the head) deepens the ray, leaving one brings it back; the ray has left
        when it is out of every shell it entered. ``step`` moves re-cast rays past the
        last hit; after ``layers`` hits a ray counts as leaving at its last hit.
        """
        count = len(origins)
        result = np.full(count, np.inf)
        travelled = np.zeros(count)
        depth = np.ones(count, np.int64)
        live = np.arange(count)
        for layer in range(layers):
            o = origins[live] + directions[live] * travelled[live, None]
            distance, tri = self._first_hit(o, directions[live])
            hit = np.isfinite(distance)
            live, distance, tri = live[hit], distance[hit], tri[hit]
            if len(live) == 0:
                break
            leaving = np.einsum("ij,ij->i", directions[live], self.face_normals[tri]) > 0.0
            depth[live] += np.where(leaving, -1, 1)
            travelled[live] += distance
            out = (depth[live] <= 0) | (layer == layers - 1)
            result[live[out]] = travelled[live[out]]
            live = live[~out]
            travelled[live] += step
        return result


def orthonormal_frames(normals: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit tangents completing each unit normal to a right-handed frame (Duff et al. 2017)."""
    x, y, z = normals[:, 0], normals[:, 1], normals[:, 2]
    sign = np.where(z >= 0.0, 1.0, -1.0)
    a = -1.0 / (sign + z)
    b = x * y * a
    t = np.stack([1.0 + sign * x * x * a, sign * b, -sign * x], axis=1)
    s = np.stack([b, sign + y * y * a, -y], axis=1)
    return t, s


def sample_points(rays: int, shifts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(len(shifts), rays) pairs in [0, 1)^2: one stratified point set, shifted per texel.

    The set is a Fibonacci lattice (well spread for any ray count); the
    Cranley-Patterson shift of each texel (``shifts``: (K, 2) in [0, 1)) turns the
    shared pattern into noise.
    """
    k = np.arange(rays)
    base1 = (k + 0.5) / rays
    base2 = (k * _GOLDEN) % 1.0
    return (base1[None, :] + shifts[:, :1]) % 1.0, (base2[None, :] + shifts[:, 1:]) % 1.0


def texel_points(surface: TexelSurface, caster: MeshRays):
    """Covered texels' points, unit shading normals and geometric normals turned to the same side."""
    p = surface.positions[surface.mask].astype(np.float64)
    n = surface.normals[surface.mask].astype(np.float64)
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-30)
    g = caster.face_normals[surface.triangle[surface.mask]]
    g = np.where(np.einsum("ij,ij->i", g, n)[:, None] < 0.0, -g, g)
    return p, n, g


def cast_texel_rays(
    surface: TexelSurface,
    caster: MeshRays,
    rays: int,
    seed: int,
    directions: Callable[[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray], np.ndarray],
    inward: bool,
    reduce: Callable[[np.ndarray], np.ndarray],
    progress: Callable[[float], None] | None = None,
    until_exit: bool = False,
) -> np.ndarray:
    """Cast ``rays`` rays from every covered texel; return ``reduce(distances)`` per texel: (texels,).

    ``reduce`` turns a chunk's (k, rays) first-hit distances (inf for misses) into
    one value per texel, so the full (texels, rays) array never exists at once.

    ``directions(n, t, s, u1, u2)`` maps the per-texel frames (n, t, s: (K, 3)) and
    sample points (u1, u2: (K, rays)) to unit directions (K, rays, 3) in the frame
    whose third axis is ``n``. Rays start ``RAY_EPSILON`` x the diagonal off the
    surface, outside (``inward`` False) or inside (True), and any ray on the wrong side
    of the texel's triangle is mirrored across its plane, so no ray starts by
    re-entering the faceted surface a smooth normal hides. With ``until_exit`` (for rays
    starting inside) the distance is to where the ray leaves the surface
    (:meth:`MeshRays.exit_distance`) rather than to its first hit.
    """
    if int(rays) < 1:
        raise ValueError(f"rays must be at least 1; got {rays}")
    rays = int(rays)
    points, normals, geometric = texel_points(surface, caster)
    count = len(points)
    shifts = np.random.default_rng(seed).random((count, 2))  # all drawn at once: chunking cannot change them
    eps = RAY_EPSILON * caster.diagonal
    side = -1.0 if inward else 1.0
    result = np.empty(count, np.float64)
    per_chunk = max(1, RAYS_PER_CHUNK // rays)
    for start in range(0, count, per_chunk):
        stop = min(count, start + per_chunk)
        n = normals[start:stop] * side
        g = geometric[start:stop] * side
        t, s = orthonormal_frames(n)
        u1, u2 = sample_points(rays, shifts[start:stop])
        d = directions(n, t, s, u1, u2)  # (k, rays, 3)
        wrong = np.einsum("krj,kj->kr", d, g)
        d = d - 2.0 * np.minimum(wrong, 0.0)[:, :, None] * g[:, None, :]
        d /= np.linalg.norm(d, axis=2, keepdims=True)
        o = points[start:stop] + eps * n
        o = np.repeat(o, rays, axis=0)
        d = d.reshape(-1, 3)
        hits = caster.exit_distance(o, d, eps) if until_exit else caster.first_hit(o, d)
        result[start:stop] = reduce(hits.reshape(-1, rays))
        if progress is not None:
            progress(stop / count)
    if count == 0 and progress is not None:
        progress(1.0)
    return result


def cosine_hemisphere(n, t, s, u1, u2):
    """Cosine-weighted directions around ``n``."""
    r = np.sqrt(u1)
    phi = 2.0 * np.pi * u2
    x, y, z = r * np.cos(phi), r * np.sin(phi), np.sqrt(np.maximum(0.0, 1.0 - u1))
    return x[..., None] * t[:, None, :] + y[..., None] * s[:, None, :] + z[..., None] * n[:, None, :]


def bake_ao(
    mesh,
    size: int = 1024,
    rays: int = 64,
    seed: int = 0,
    dilation: int = 8,
    progress: Callable[[float], None] | None = None,
) -> np.ndarray:
    """Ambient occlusion of ``mesh`` as a (size, size) float32 map in [0, 1], 1 = unoccluded.

    ``rays`` cosine-distributed rays per texel; occluders further than a quarter of
    the mesh's bounding-box diagonal (``AO_MAX_DISTANCE``) are ignored, so a closed
    head does not occlude itself across its whole width. The same ``seed`` gives the
    same map. ``progress(fraction_done)`` is called after every chunk of rays. The
    result is dilated ``dilation`` texels past the UV islands; texels further out are 1.
    """
    surface = rasterize_uv(mesh, size)
    caster = MeshRays(mesh)
    ao = np.ones((surface.size, surface.size), np.float32)
    if surface.mask.any():
        reach = AO_MAX_DISTANCE * caster.diagonal
        ao[surface.mask] = cast_texel_rays(
            surface, caster, rays, seed, cosine_hemisphere, inward=False,
            reduce=lambda distance: (distance > reach).mean(axis=1), progress=progress,
        )
    elif progress is not None:
        progress(1.0)
    return dilate(ao, surface.mask, dilation)
