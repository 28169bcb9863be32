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
