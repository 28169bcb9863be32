"""The triangle mesh as the renderer sees it, whatever file it came from."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import DermisError


@dataclass(frozen=True)
class Mesh:
    """An indexed triangle mesh in object space.

    ``uvs`` always use dermis' internal convention: origin at the *top-left* of
    the image (v = 0 is the first image row), as glTF. Loaders convert from the
    file's convention, so shaders and bakes never have to know it.
    ``tangents`` are MikkTSpace-style: xyz tangent and w = handedness (+1/-1).
    Triangles wind counter-clockwise seen from their front.
    """

    positions: np.ndarray  # (N, 3) float32
    normals: np.ndarray  # (N, 3) float32, unit length
    uvs: np.ndarray  # (N, 2) float32, top-left origin
    indices: np.ndarray  # (M, 3) uint32
    tangents: np.ndarray  # (N, 4) float32
    name: str = "mesh"
    # glTF's material.doubleSided: false (the default) means back faces are culled; an
    # open scan that must show its inside sets it. OBJ has no such flag: single-sided.
    double_sided: bool = False

    @property
    def vertex_count(self) -> int:
        return int(self.positions.shape[0])

    @property
    def triangle_count(self) -> int:
        return int(self.indices.shape[0])

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        return self.positions.min(axis=0), self.positions.max(axis=0)


def validate_arrays(source: str, positions, normals, uvs, indices) -> None:
    """Refuse geometry the renderer cannot draw, naming ``source``."""
    if positions.ndim != 2 or positions.shape[1] != 3 or len(positions) == 0:
        raise DermisError(f"{source}: the mesh has no vertex positions")
    if indices.ndim != 2 or indices.shape[1] != 3 or len(indices) == 0:
        raise DermisError(f"{source}: the mesh has no triangles")
    if not np.isfinite(positions).all():
        bad = int((~np.isfinite(positions).all(axis=1)).sum())
        raise DermisError(f"{source}: {bad} vertex positions are NaN or infinite; repair the mesh and export it again")
    if indices.min() < 0 or indices.max() >= len(positions):
        raise DermisError(f"{source}: triangle indices point past the {len(positions)} vertices; the file is corrupt")
    if uvs is not None and not np.isfinite(uvs).all():
        raise DermisError(f"{source}: texture coordinates contain NaN or infinite values")
    if normals is not None and not np.isfinite(normals).all():
        raise DermisError(f"{source}: vertex normals contain NaN or infinite values")


MAX_COORDINATE = 1e9  # mesh units; float32 view, shadow and ray math square coordinates


def validate_float32_geometry(source: str, positions, indices) -> None:
    """Refuse geometry that is finite in the file but not drawable as float32: coordinates past
    ``MAX_COORDINATE`` (they overflow once squared), or a mesh with no area once rounded to float32
    (every vertex at one point or on one line)."""
    positions = np.asarray(positions, np.float64)
    largest = float(np.abs(positions).max())
    if largest > MAX_COORDINATE:
        raise DermisError(f"{source}: a vertex lies {largest:.3g} units from the origin (more than {MAX_COORDINATE:.0e}); "
                          "scale the mesh down and export it again")
    p32 = positions.astype(np.float32).astype(np.float64)
    tri = p32[np.asarray(indices)]
    area2 = np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    if not (area2 > 0).any():
        raise DermisError(f"{source}: every triangle has zero area (the vertices lie at one point or on one line); "
                          "the mesh is empty or corrupt")
