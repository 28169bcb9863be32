"""Mesh files in: glTF 2.0 (.glb/.gltf) and OBJ, through trimesh.

Everything leaves here as a :class:`Mesh` in dermis' conventions: triangles,
smooth unit normals, MikkTSpace tangents, UVs with a top-left origin.
"""

from __future__ import annotations

import logging
from pathlib import Path
from urllib.parse import unquote

import numpy as np

from ..errors import DermisError
from ..native_output import quiet_native_output
from ..user_paths import confined, input_file, kind_of
from .gltf_data import read_document
from .maps import MapImage
from .obj_check import check_obj_text
from .mesh import Mesh, validate_arrays, validate_float32_geometry
from .tangents import compute_tangents

# trimesh logs what it skips (a texture it cannot open) through `logging`; with no handler Python would
# print those lines raw. dermis checks what it needs itself and says it in its own words.
logging.getLogger("trimesh").addHandler(logging.NullHandler())
logging.getLogger("trimesh").propagate = False

MESH_SUFFIXES = {".glb", ".gltf", ".obj"}
UV_ORIGINS = ("top-left", "bottom-left")
# glTF defines a top-left origin, OBJ (like OpenGL) a bottom-left one.
DEFAULT_UV_ORIGIN = {".glb": "top-left", ".gltf": "top-left", ".obj": "bottom-left"}


def check_uv_origin(origin: str) -> str:
    if origin not in UV_ORIGINS:
        raise DermisError(f"uv origin '{origin}' is not one of {', '.join(UV_ORIGINS)}")
    return origin


def weld_positions(positions: np.ndarray) -> np.ndarray:
    """Each vertex's index among the distinct positions (to a micrometre-ish rounding): UV seams' copies share one."""
    _, weld = np.unique(np.round(positions, 6), axis=0, return_inverse=True)
    return weld.reshape(-1)


def smooth_normals(positions: np.ndarray, indices: np.ndarray, weld: np.ndarray | None = None) -> np.ndarray:
    """Area-weighted vertex normals, shared by every copy of a position (so UV seams stay smooth).
    ``weld``: :func:`weld_positions` of the shape, when it is known already (a morph target's moved shape
    keeps its base's)."""
    weld = weld_positions(positions) if weld is None else weld
    tri = positions[indices]
    face = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])  # length = 2 * area
    acc = np.zeros((weld.max() + 1, 3))
    for k in range(3):
        np.add.at(acc, weld[indices[:, k]], face)
    n = acc[weld]
    length = np.linalg.norm(n, axis=1, keepdims=True)
    fallback = np.array([[0.0, 1.0, 0.0]])
    return np.where(length > 1e-20, n / np.maximum(length, 1e-20), fallback)


def referenced_files(path: Path) -> list[Path]:
    """The other files a mesh file names: a glTF's buffers and images, an OBJ's material libraries and
    their texture maps (data: URIs excluded)."""
    suffix = path.suffix.lower()
    found: list[Path] = []
    if suffix in (".gltf", ".glb"):
        document, _ = read_document(path)
        for group in ("buffers", "images"):
            items = document.get(group)
            for item in items if isinstance(items, list) else []:
                uri = item.get("uri") if isinstance(item, dict) else None
                if isinstance(uri, str) and not uri.startswith("data:"):
                    found.append(path.parent / unquote(uri))
    elif suffix == ".obj":
        for line in path.read_text(errors="replace").splitlines():
            if line.startswith("mtllib"):
                for name in line.split()[1:]:
                    mtl = path.parent / name
                    found.append(mtl)
                    if kind_of(mtl, "material library") == "file":
                        for entry in mtl.read_text(errors="replace").splitlines():
                            parts = entry.split()
                            if parts and parts[0].lower().startswith(("map_", "bump", "disp", "norm")):
                                found.append(mtl.parent / parts[-1])
    return found


def _load_obj_parts(path: Path):
    """The OBJ's meshes through trimesh (its MTL materials with them)."""
    import trimesh

    try:
        with quiet_native_output():
            loaded = trimesh.load(str(path), process=False)
            parts = []
            if isinstance(loaded, trimesh.Trimesh):
                parts = [loaded]
            elif isinstance(loaded, trimesh.Scene):
                parts = [g for g in loaded.geometry.values() if isinstance(g, trimesh.Trimesh) and len(g.faces)]
    except Exception as exc:  # a parser of untrusted bytes: trimesh and its readers raise many types
        reason = str(exc).strip().splitlines()[0][:160] if str(exc).strip() else type(exc).__name__
        raise DermisError(f"{path}: cannot read this OBJ file ({reason}); it may be truncated or corrupt") from None
    if not parts:
        raise DermisError(f"{path}: the file holds no triangle mesh; export the head as a mesh with UVs")
    return parts


def _obj_geometry(path: Path, notices: list[str]):
    """(positions, normals or None, stored UVs (bottom-left origin), triangles, double-sided, maps) of an OBJ."""
    parts = _load_obj_parts(path)
    positions, normals, uvs, indices, offset = [], [], [], [], 0
    for geom in parts:
        uv = getattr(geom.visual, "uv", None)
        if uv is None or len(uv) != len(geom.vertices):
            raise DermisError(f"{path}: the mesh has no texture coordinates (vt lines); dermis needs UVs for its maps "
                              "(unwrap the mesh first, for example with Blender's Smart UV Project or xatlas)")
        uv = np.asarray(uv)
        if uv.ndim != 2 or uv.shape[1] < 2 or uv.dtype.kind not in "fiu":
            raise DermisError(f"{path}: texture coordinates need two numbers (u, v) per vertex; the file is corrupt")
        p = np.asarray(geom.vertices, np.float64)
        validate_arrays(str(path), p, None, uv[:, :2], np.asarray(geom.faces))
        # trimesh computes normals lazily when the file has none; only take the file's own.
        has_normals = "vertex_normals" in geom._cache.cache
        with np.errstate(all="ignore"):  # NaN or zero normals in the file are replaced by the caller
            normals.append(np.asarray(geom.vertex_normals, np.float64) if has_normals else None)
        positions.append(p)
        uvs.append(np.asarray(uv[:, :2], np.float64))
        indices.append(np.asarray(geom.faces, np.int64) + offset)
        offset += len(p)
    if len(parts) > 1:
        notices.append(f"{path}: {len(parts)} mesh parts merged into one; the first part's material maps are used")
    normal = None if any(n is None for n in normals) else np.concatenate(normals)
    return (np.concatenate(positions), normal, np.concatenate(uvs), np.concatenate(indices), False,
            _material_maps(parts[0], str(path), notices))


def _gltf_geometry(path: Path, notices: list[str]):
    """The same for a glTF 2.0 file (scene.gltf_mesh), UVs as stored (top-left origin), and its rig
    (scene.gltf_rig; None without one): then the positions and normals are the rig's rest shape."""
    from .gltf_data import GltfFile
    from .gltf_material import material_maps
    from .gltf_mesh import read_gltf_mesh
    from .gltf_rig import read_gltf_rig

    gltf = GltfFile(path)
    mesh = read_gltf_mesh(gltf)
    notices.extend(mesh.notices)
    rigged = read_gltf_rig(gltf, mesh, notices, smooth_normals, weld_positions)
    maps = material_maps(gltf, mesh.material, notices)
    if rigged is None:
        return mesh.positions, mesh.normals, mesh.uvs, mesh.indices, mesh.double_sided, maps, None
    return rigged.positions, rigged.normals, mesh.uvs, rigged.indices, mesh.double_sided, maps, rigged.rig


MAX_UV = 1e6  # texture coordinates: a scan's lie in [0, 1]; tiling rarely passes a few hundred


def _drop_degenerate_triangles(positions, indices, path: Path, notices: list[str]):
    """Triangles without area in float32 (repeated or collinear corners) cover nothing and give the
    visibility buffer's barycentric rebuild nothing to divide by: dropped, as engines do, with a notice."""
    p32 = positions.astype(np.float32).astype(np.float64)
    tri = p32[indices]
    keep = np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1) > 0
    if not keep.all():
        notices.append(f"{path}: {int((~keep).sum())} of {len(indices)} triangles have no area and are left out")
    return indices[keep]


def _material_maps(geom, source: str, notices: list[str]) -> dict[str, MapImage]:
    """An OBJ's MTL textures as trimesh reads them (map_Kd as the colour map, sRGB), as dermis maps."""
    from PIL import Image

    from ..images import check_image_header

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
        if not isinstance(image, Image.Image):
            notices.append(f"{source}: the material's {attribute} is not an image ({type(image).__name__}); ignored")
            continue
        where = f"{source} ({attribute})"
        check_image_header(image.size, where)
        try:  # trimesh opens embedded images lazily: their bytes are decoded here
            with quiet_native_output():
                data = np.asarray(image.convert("RGB"))
        except Exception as exc:  # a decoder of untrusted bytes
            raise DermisError(f"{where}: the embedded image cannot be decoded ({' '.join(str(exc).split())[:120]}); "
                              "re-export the file with a good texture") from None
        data = data[:, :, channel : channel + 1] if channel is not None else data
        maps[kind] = MapImage(kind, np.ascontiguousarray(data), space, where)
    return maps


def load_mesh(path: str | Path, uv_origin: str | None = None, notices: list[str] | None = None,
              confine: str | Path | None = None):
    """Read a mesh file; return ``(Mesh, maps embedded in the file)``.

    ``uv_origin`` says where the file's v = 0 lies in its images; it defaults to the
    format's own convention. A mesh without UVs is refused: its maps could not be placed.
    ``confine``: the mesh file and every file it names must lie inside this folder (dermis.user_paths).
    """
    mesh, maps, _ = load_rigged_mesh(path, uv_origin, notices, confine)
    return mesh, maps


def load_rigged_mesh(path: str | Path, uv_origin: str | None = None, notices: list[str] | None = None,
                     confine: str | Path | None = None):
    """:func:`load_mesh`, and the file's rig: ``(Mesh, maps, Rig or None)``. The Mesh is the rig's rest
    pose (``deform(rig, rest_pose(rig))`` gives its positions, normals and tangents back), its vertices
    the rig's, in the same order. An OBJ, or a glTF without morph targets, skins or animations: None."""
    path = Path(path)
    notices = notices if notices is not None else []
    suffix = path.suffix.lower()
    if suffix not in MESH_SUFFIXES:
        raise DermisError(f"{path}: unsupported mesh format '{suffix or path.name}'; use .glb, .gltf or .obj")
    input_file(path, "mesh file")
    origin = check_uv_origin(uv_origin or DEFAULT_UV_ORIGIN[suffix])
    if confine is not None:
        confined(path, confine, "mesh")
        for other in referenced_files(path):
            confined(other, confine, str(path))
    if suffix == ".obj":
        check_obj_text(path, notices)
        positions, file_normals, uv, indices, double_sided, maps = _obj_geometry(path, notices)
        rig = None
    else:
        positions, file_normals, uv, indices, double_sided, maps, rig = _gltf_geometry(path, notices)
    validate_arrays(str(path), positions, None, uv, indices)
    validate_float32_geometry(str(path), positions, indices)
    indices = _drop_degenerate_triangles(positions, indices, path, notices)
    smooth = smooth_normals(positions, indices)
    if file_normals is None:
        normal = smooth
    else:
        # the file's normals, except where they are zero, NaN or infinite (then the smooth ones)
        with np.errstate(all="ignore"):
            length = np.linalg.norm(file_normals, axis=1, keepdims=True)
            normal = np.where(np.isfinite(length) & (length > 1e-12), file_normals / length, smooth)
    largest_uv = float(np.abs(uv).max())
    if largest_uv > MAX_UV:
        raise DermisError(f"{path}: a texture coordinate is {largest_uv:.3g} (more than {MAX_UV:.0e}); "
                          "the UVs are corrupt")
    # v as the file stores it; dermis keeps the top-left origin
    uv = np.stack([uv[:, 0], uv[:, 1] if origin == "top-left" else 1.0 - uv[:, 1]], axis=1)
    validate_arrays(str(path), positions, normal, uv, indices)

    tangents = compute_tangents(positions, normal, uv, indices)
    mesh = Mesh(
        positions.astype(np.float32),
        normal.astype(np.float32),
        uv.astype(np.float32),
        indices.astype(np.uint32),
        tangents,
        name=path.stem,
        double_sided=double_sided,
    )
    return mesh, maps, _rest_framed(rig, mesh)


def _rest_framed(rig, mesh: Mesh):
    """The rig given the rest mesh's normals and MikkTSpace tangents as its bind frame."""
    if rig is None:
        return None
    from ..animation.pose import rest_pose
    from ..animation.rig import with_rest_frame

    return with_rest_frame(rig, rest_pose(rig), mesh.normals, mesh.tangents)
