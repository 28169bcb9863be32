"""Mesh files in: glTF 2.0 (.glb/.gltf) and OBJ, through trimesh.

Everything leaves here as a :class:`Mesh` in dermis' conventions: triangles,
smooth unit normals, MikkTSpace tangents, UVs with a top-left origin.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np

from ..errors import DermisError
from .maps import MapImage
from .mesh import Mesh, validate_arrays
from .tangents import compute_tangents

MESH_SUFFIXES = {".glb", ".gltf", ".obj"}
UV_ORIGINS = ("top-left", "bottom-left")
# glTF defines a top-left origin, OBJ (like OpenGL) a bottom-left one.
DEFAULT_UV_ORIGIN = {".glb": "top-left", ".gltf": "top-left", ".obj": "bottom-left"}


def check_uv_origin(origin: str) -> str:
    if origin not in UV_ORIGINS:
        raise DermisError(f"uv origin '{origin}' is not one of {', '.join(UV_ORIGINS)}")
    return origin


def smooth_normals(positions: np.ndarray, indices: np.ndarray) -> np.ndarray:
    """Area-weighted vertex normals, shared by every copy of a position (so UV seams stay smooth)."""
    _, weld = np.unique(np.round(positions, 6), axis=0, return_inverse=True)
    weld = weld.reshape(-1)
    tri = positions[indices]
    face = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])  # length = 2 * area
    acc = np.zeros((weld.max() + 1, 3))
    for k in range(3):
        np.add.at(acc, weld[indices[:, k]], face)
    n = acc[weld]
    length = np.linalg.norm(n, axis=1, keepdims=True)
    fallback = np.array([[0.0, 1.0, 0.0]])
    return np.where(length > 1e-20, n / np.maximum(length, 1e-20), fallback)


def _load_trimesh_scene(path: Path):
    import trimesh

    try:
        with warnings.catch_warnings():  # trimesh warns about material-less OBJ texture slots
            warnings.simplefilter("ignore", RuntimeWarning)
            loaded = trimesh.load(str(path), process=False)
    except Exception as exc:  # trimesh raises many types for broken files
        reason = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise DermisError(f"{path}: cannot read this {path.suffix} file ({reason}); it may be truncated or corrupt") from None
    if isinstance(loaded, trimesh.Trimesh):
        return [(loaded, np.identity(4))]
    parts = []
    if isinstance(loaded, trimesh.Scene):
        for node in loaded.graph.nodes_geometry:
            transform, name = loaded.graph[node]
            geom = loaded.geometry[name]
            if isinstance(geom, trimesh.Trimesh) and len(geom.faces):
                parts.append((geom, np.asarray(transform, np.float64)))
    if not parts:
        raise DermisError(f"{path}: the file holds no triangle mesh; export the head as a mesh with UVs")
    return parts


def _material_maps(geom, source: str) -> dict[str, MapImage]:
    """glTF material textures as dermis maps (colour spaces as the glTF spec defines them)."""
    material = getattr(geom.visual, "material", None)
    maps: dict[str, MapImage] = {}
    if material is None:
        return maps
    wanted = (
        ("baseColorTexture", "color", "srgb", None),
        ("normalTexture", "normal", "linear", None),
        ("occlusionTexture", "ao", "linear", 0),  # glTF stores occlusion in the red channel
    )
    for attribute, kind, space, channel in wanted:
        image = getattr(material, attribute, None)
        if image is None:
            continue
        data = np.asarray(image.convert("RGB"))
        data = data[:, :, channel : channel + 1] if channel is not None else data
        maps[kind] = MapImage(kind, np.ascontiguousarray(data), space, f"{source} ({attribute})")
    return maps


def load_mesh(path: str | Path, uv_origin: str | None = None, notices: list[str] | None = None):
    """Read a mesh file; return ``(Mesh, maps embedded in the file)``.

    ``uv_origin`` says where the file's v = 0 lies in its images; it defaults to the
    format's own convention. A mesh without UVs is refused: its maps could not be placed.
    """
    path = Path(path)
    notices = notices if notices is not None else []
    if not path.is_file():
        raise DermisError(f"{path}: mesh file not found")
    suffix = path.suffix.lower()
    if suffix not in MESH_SUFFIXES:
        raise DermisError(f"{path}: unsupported mesh format '{suffix}'; use .glb, .gltf or .obj")
    origin = check_uv_origin(uv_origin or DEFAULT_UV_ORIGIN[suffix])

    parts = _load_trimesh_scene(path)
    positions, normals, uvs, indices, offset = [], [], [], [], 0
    for geom, transform in parts:
        uv = getattr(geom.visual, "uv", None)
        if uv is None or len(uv) != len(geom.vertices):
            raise DermisError(
                f"{path}: the mesh has no texture coordinates (UVs); unwrap it in your DCC tool "
                "(or run `xatlas`) and export it again"
            )
        p = np.asarray(geom.vertices, np.float64)
        validate_arrays(str(path), p, None, np.asarray(uv), np.asarray(geom.faces))
        p = p @ transform[:3, :3].T + transform[:3, 3]
        # trimesh computes normals lazily when the file has none; only take the file's own.
        has_normals = "vertex_normals" in geom._cache.cache
        n = np.asarray(geom.vertex_normals, np.float64) @ np.linalg.inv(transform[:3, :3]) if has_normals else None
        positions.append(p)
        normals.append(n)
        uvs.append(np.asarray(uv, np.float64))
        indices.append(np.asarray(geom.faces, np.int64) + offset)
        offset += len(p)
    if len(parts) > 1:
        notices.append(f"{path}: {len(parts)} mesh parts merged into one; the first part's material maps are used")

    positions = np.concatenate(positions)
    indices = np.concatenate(indices)
    if any(n is None for n in normals) or not np.isfinite(np.concatenate(normals)).all():
        normal = smooth_normals(positions, indices)
    else:
        normal = np.concatenate(normals)
        normal /= np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-20)
    uv = np.concatenate(uvs)
    # trimesh hands out OpenGL-style UVs: it flips glTF's v on load and leaves OBJ's raw.
    raw_v = 1.0 - uv[:, 1] if suffix in (".glb", ".gltf") else uv[:, 1]
    uv = np.stack([uv[:, 0], raw_v if origin == "top-left" else 1.0 - raw_v], axis=1)
    validate_arrays(str(path), positions, normal, uv, indices)

    tangents = compute_tangents(positions, normal, uv, indices)
    mesh = Mesh(
        positions.astype(np.float32),
        normal.astype(np.float32),
        uv.astype(np.float32),
        indices.astype(np.uint32),
        tangents,
        name=path.stem,
        double_sided=any(bool(getattr(getattr(g.visual, "material", None), "doubleSided", False)) for g, _ in parts),
    )
    return mesh, _material_maps(parts[0][0], str(path))
