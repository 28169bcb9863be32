"""The procedural default head: what ``dermis render`` shows when given no scene.

Approach. The head is a smooth signed-distance function (SDF) in metres: an
ellipsoidal cranium, a lower face and jaw, a neck, and the features the skin
techniques need (brow ridge, eye sockets with closed lids, cheekbones, nose with
alar wings and nostrils, lips, chin), joined with smooth unions so the skin
flows between them as it does over bone and fat. It is turned into a mesh by
casting one ray per vertex of a longitude/latitude grid and finding where the
ray crosses the surface; the grid's (u, v) *is* the texture parameterisation,
so every texel can be mapped back to the 3D point it covers with the same
function, and the maps (``default_head_maps``) are painted from 3D positions
with features exactly where the geometry has them.

* Longitude ``u`` runs once round the head with its seam at the back, and is
  warped so the face gets about four times the vertices and texels of the back
  of the head. Latitude ``v`` runs from the crown (a pole) down to the open end
  of the neck, denser over the face.
* The rays start at one point inside the head, except for the lowest rows: there
  the start slides down the neck's axis so the rays walk down the throat and the
  nape instead of crowding into a few rows. Rays that start lower and point
  further down never cross, so the map stays one-to-one.
* The ears are not star-shaped from any point, so they are separate closed
  shells (thin flaps with a rolled rim, a concha and an antihelix) whose
  attached side sinks into the head. Each has its own UV island in a strip below
  the head's island.

Everything is vectorised numpy and free of randomness here (the maps' noise uses
fixed seeds), so the same call gives identical arrays every time. The shape itself
lives in ``default_head_geometry``; this module joins its grids into the mesh.
"""

from __future__ import annotations

import numpy as np

from .default_head_geometry import (EAR_COLUMNS, EAR_ISLANDS, EAR_ROWS, HEAD_COLUMNS, HEAD_ROWS, HEAD_V_EXTENT,
                                    MAP_GRID_REFINE, ear_frame, ear_psi, ear_surface, head_sdf_normal, head_surface)
from .default_head_maps import paint_maps
from .maps import MapImage
from .mesh import Mesh
from .tangents import compute_tangents


def _head_grid_indices() -> np.ndarray:
    """The head grid has a pole at the crown only; its last row is the neck's open rim."""
    w = HEAD_COLUMNS + 1
    i, j = np.meshgrid(np.arange(HEAD_COLUMNS), np.arange(HEAD_ROWS - 1))
    a = j * w + i
    b, c, d = a + 1, a + w, a + w + 1
    first = np.stack([a, c, d], axis=-1).reshape(-1, 3)
    second = np.stack([a, d, b], axis=-1)[1:].reshape(-1, 3)  # row 0's second triangles are degenerate
    return np.concatenate([first, second])


def _ear_grid_indices(first: int) -> np.ndarray:
    """Ear shells have poles at both ends (lateral and medial)."""
    w = EAR_COLUMNS + 1
    i, j = np.meshgrid(np.arange(EAR_COLUMNS), np.arange(EAR_ROWS - 1))
    a = j * w + i
    b, c, d = a + 1, a + w, a + w + 1
    first_tris = np.stack([a, c, d], axis=-1)[:-1].reshape(-1, 3)  # last row's are degenerate
    second_tris = np.stack([a, d, b], axis=-1)[1:].reshape(-1, 3)  # first row's are degenerate
    return np.concatenate([first_tris, second_tris]) + first


def _accumulated_normals(positions: np.ndarray, tris: np.ndarray) -> np.ndarray:
    """Area-weighted vertex normals, shared by vertices at the same spot (seams, poles)."""
    p0, p1, p2 = positions[tris[:, 0]], positions[tris[:, 1]], positions[tris[:, 2]]
    face = np.cross(p1 - p0, p2 - p0)
    _, spot = np.unique(np.round(positions, 7), axis=0, return_inverse=True)
    spot = spot.reshape(-1)
    acc = np.zeros((spot.max() + 1, 3))
    for k in range(3):
        np.add.at(acc, spot[tris[:, k]], face)
    n = acc[spot]
    return n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-20)


def head_island_uv(u, v):
    """Texture coordinates of head parameters (u, v)."""
    return np.stack([u, v * HEAD_V_EXTENT], axis=-1)


def ear_island_uv(side: int, alpha, t):
    """Texture coordinates of ear shell parameters (alpha, row parameter t)."""
    u0, v0, u1, v1 = EAR_ISLANDS[side]
    s = alpha / (2.0 * np.pi)
    if side > 0:  # run u the other way on the +X ear, so every island has the head's UV winding
        s = 1.0 - s
    return np.stack([u0 + (u1 - u0) * s, v0 + (v1 - v0) * t], axis=-1)


def sample_head_grid(refine: int = 2) -> np.ndarray:
    """Head surface points on a (rows, columns, 3) parameter grid ``refine`` times the mesh's.

    Every ``refine``-th sample is a mesh vertex; the maps interpolate the rest.
    Column 0 and the last column are the seam (identical points); row 0 is the crown.
    """
    u = np.linspace(0.0, 1.0, HEAD_COLUMNS * refine + 1)
    v = np.linspace(0.0, 1.0, (HEAD_ROWS - 1) * refine + 1)
    uu, vv = np.meshgrid(u, v)
    grid = head_surface(uu, vv)
    grid[0] = grid[0].mean(axis=0)  # the pole: one point, whatever the rounding
    grid[:, -1] = grid[:, 0]  # the seam's duplicates coincide exactly
    return grid


def _head_part(grid: np.ndarray, refine: int):
    pos = grid[::refine, ::refine].reshape(-1, 3)
    normals = head_sdf_normal(pos)
    w = HEAD_COLUMNS + 1
    normals[:w] = normals[:w].mean(axis=0)
    normals[w - 1 :: w] = normals[::w]
    uu, vv = np.meshgrid(np.linspace(0.0, 1.0, w), np.linspace(0.0, 1.0, HEAD_ROWS))
    uv = head_island_uv(uu, vv).reshape(-1, 2)
    return pos, normals, uv, _head_grid_indices()


def _ear_part(side: int, first: int):
    frame = ear_frame(side)
    alpha = np.linspace(0.0, 2.0 * np.pi, EAR_COLUMNS + 1)
    t = np.linspace(0.0, 1.0, EAR_ROWS)
    aa, tt = np.meshgrid(alpha, t)
    pos = ear_surface(frame, aa, ear_psi(tt)).reshape(-1, 3)
    w = EAR_COLUMNS + 1
    pos[w - 1 :: w] = pos[0::w]  # seam duplicates share the exact position
    pos[:w] = pos[:w].mean(axis=0)  # poles are single points
    pos[-w:] = pos[-w:].mean(axis=0)
    tris = _ear_grid_indices(0)
    if side > 0:  # alpha runs clockwise seen from outside the +X ear; the mirrored -X frame already flips it
        tris = tris[:, ::-1]
    normals = _accumulated_normals(pos, tris)
    uv = ear_island_uv(side, aa, tt).reshape(-1, 2)
    return pos, normals, uv, tris + first


def build_default_head(texture_size: int = 512) -> tuple[Mesh, dict[str, MapImage]]:
    """The embedded default head (metres, +Y up, facing +Z) and a map for every kind.

    Returns the mesh (about 3,500 vertices, UV-unwrapped, with tangents) and a
    ``texture_size`` square MapImage for every kind in ``MAP_KINDS``.
    """
    if int(texture_size) != texture_size or texture_size < 16:
        raise ValueError(f"texture_size must be a whole number of texels, at least 16; got {texture_size!r}")
    texture_size = int(texture_size)
    grid = sample_head_grid(MAP_GRID_REFINE)
    parts = [_head_part(grid, MAP_GRID_REFINE)]
    first = len(parts[0][0])
    for side in (+1, -1):
        parts.append(_ear_part(side, first))
        first += len(parts[-1][0])
    positions = np.concatenate([p[0] for p in parts])
    normals = np.concatenate([p[1] for p in parts])
    uvs = np.concatenate([p[2] for p in parts])
    indices = np.concatenate([p[3] for p in parts])
    # The grids' corner duplicates at the poles belong to no triangle: drop them.
    used = np.zeros(len(positions), bool)
    used[indices.ravel()] = True
    remap = np.cumsum(used) - 1
    positions, normals, uvs = positions[used].astype(np.float32), normals[used].astype(np.float32), uvs[used]
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    uvs, indices = uvs.astype(np.float32), remap[indices].astype(np.uint32)
    tangents = compute_tangents(positions, normals, uvs, indices)
    mesh = Mesh(positions, normals, uvs, indices, tangents, name="default head")
    maps = paint_maps(texture_size, grid)
    from ..bake.curvature import bake_curvature

    curvature = bake_curvature(mesh, 1.0, size=texture_size)  # modelled in metres
    maps["curvature"] = MapImage("curvature", np.clip(np.rint(curvature * 255.0), 0, 255).astype(np.uint8)[..., None],
                                 "linear", "procedural default head (dermis bake curvature)")
    return mesh, maps


_MESH_FIELDS = ("positions", "normals", "uvs", "indices", "tangents")


def default_head(texture_size: int = 512) -> tuple[Mesh, dict[str, MapImage]]:
    """:func:`build_default_head`, made once (about 1.8 s) and read back from the cache (dermis.disk_cache)
    after (each call gets arrays of its own)."""
    import json

    from ..disk_cache import cached_arrays

    def build() -> dict[str, np.ndarray]:
        mesh, maps = build_default_head(texture_size)
        arrays = {f"mesh.{field}": getattr(mesh, field) for field in _MESH_FIELDS}
        arrays.update({f"map.{kind}": image.data for kind, image in maps.items()})
        meta = {kind: [image.color_space, image.source] for kind, image in maps.items()}
        arrays["meta"] = np.array(json.dumps(meta))
        return arrays

    arrays = cached_arrays("default-head", {"texture_size": int(texture_size)}, (), build)
    mesh = Mesh(*(arrays[f"mesh.{field}"] for field in _MESH_FIELDS), name="default head")
    meta = json.loads(str(arrays["meta"]))
    maps = {kind: MapImage(kind, arrays[f"map.{kind}"], space, source) for kind, (space, source) in meta.items()}
    return mesh, maps
