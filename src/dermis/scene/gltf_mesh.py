"""A glTF 2.0 file's scene as one mesh for dermis: the node hierarchy walked (matrix or TRS), every
triangle primitive with TEXCOORD_0 of every mesh instance merged (strips and fans turned into
triangles), and the first merged primitive's material read for the maps.

What dermis reads, ignores with a notice, or refuses by name is listed in ``EXTENSIONS_READ``,
``EXTENSIONS_IGNORED`` and the checks below; every refusal is one line in the format's words. Where each
merged primitive came from (``GltfMesh.parts``) lets scene.gltf_rig read its morph targets and skin.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import numpy as np

from .gltf_data import GltfFile

TRIANGLES, TRIANGLE_STRIP, TRIANGLE_FAN = 4, 5, 6
MODE_NAMES = {0: "POINTS", 1: "LINES", 2: "LINE_LOOP", 3: "LINE_STRIP", 4: "TRIANGLES", 5: "TRIANGLE_STRIP",
              6: "TRIANGLE_FAN"}
# extensions whose data dermis reads (a file may require them)
EXTENSIONS_READ = {"KHR_mesh_quantization", "KHR_texture_transform", "EXT_texture_webp"}
# extensions that change nothing dermis draws, or whose look dermis' skin shading replaces: told, then ignored
EXTENSIONS_IGNORED = {
    "KHR_materials_clearcoat": "the clear coat", "KHR_materials_variants": "the material variants (the default is used)",
    "KHR_materials_sheen": "the sheen", "KHR_materials_transmission": "the transmission",
    "KHR_materials_volume": "the volume", "KHR_materials_ior": "the index of refraction (skin's own is used)",
    "KHR_materials_specular": "the specular factors", "KHR_materials_iridescence": "the iridescence",
    "KHR_materials_anisotropy": "the anisotropy", "KHR_materials_unlit": "unlit shading",
    "KHR_materials_dispersion": "the dispersion", "KHR_materials_diffuse_transmission": "the diffuse transmission",
    "KHR_lights_punctual": "the file's lights (the scene's are used)", "KHR_xmp_json_ld": "the XMP metadata",
    "KHR_animation_pointer": "the animation pointers", "KHR_materials_pbrSpecularGlossiness": "the specular-glossiness",
    "EXT_mesh_gpu_instancing": "the GPU instances (each mesh is drawn once)",
    "KHR_materials_emissive_strength": "the emission",
}
# UV attributes: float, or (KHR_mesh_quantization) normalized unsigned bytes and shorts; signed and unnormalized
# integers as quantized coordinates
UV_TYPES = {5121: True, 5123: True, 5120: True, 5122: True}
POSITION_TYPES = {5120: True, 5121: True, 5122: True, 5123: True}
NORMAL_TYPES = {5120: False, 5122: False}


@dataclass
class GltfMesh:
    """The merged triangles in the file's metres, UVs as stored (top-left origin), and what the
    material gives."""

    positions: np.ndarray
    normals: np.ndarray | None  # None: some primitive has none (the caller makes smooth ones)
    uvs: np.ndarray
    indices: np.ndarray
    double_sided: bool
    material: dict | None  # the first merged primitive's material (its JSON)
    uv_set: int  # the TEXCOORD_n the material's textures use
    uv_transform: dict | None  # KHR_texture_transform shared by the material's textures
    notices: list[str] = field(default_factory=list)
    parts: list[GltfPart] = field(default_factory=list)  # where each merged primitive came from, in order
    scene_nodes: frozenset = frozenset()  # the indices of every node of the scene drawn


@dataclass(frozen=True, eq=False)
class GltfPart:
    """One merged primitive: its node, mesh and primitive index, its vertex and triangle counts in the
    merged arrays (in order), and the node's world transform (scene.gltf_rig reads its rig from these)."""

    node: int
    mesh: int
    primitive: int
    vertex_count: int
    triangle_count: int
    world: np.ndarray


def _node_matrix(gltf: GltfFile, node: dict, where: str) -> np.ndarray:
    """A node's local transform: its ``matrix`` (column-major), else translation x rotation x scale."""
    if "matrix" in node:
        matrix = gltf.numbers(node, "matrix", 16, where, None).reshape(4, 4).T
        if not np.allclose(matrix[3], (0.0, 0.0, 0.0, 1.0)):
            raise gltf.fail(f"{where}: its matrix's last row is not (0, 0, 0, 1); glTF allows affine transforms only")
        return matrix
    t = gltf.numbers(node, "translation", 3, where, [0.0, 0.0, 0.0])
    x, y, z, w = gltf.numbers(node, "rotation", 4, where, [0.0, 0.0, 0.0, 1.0])
    s = gltf.numbers(node, "scale", 3, where, [1.0, 1.0, 1.0])
    norm = np.sqrt(x * x + y * y + z * z + w * w)
    if not norm > 0:
        raise gltf.fail(f"{where}: its rotation quaternion is zero; the file is corrupt")
    x, y, z, w = x / norm, y / norm, z / norm, w / norm
    r = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                  [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                  [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
    m = np.identity(4)
    m[:3, :3] = r * s[None, :]
    m[:3, 3] = t
    return m


def mesh_instances(gltf: GltfFile) -> list[tuple[int, np.ndarray]]:
    """(mesh index, world transform) of every node with a mesh in the scene drawn."""
    return [(node["mesh"], world) for _, node, world in scene_walk(gltf) if "mesh" in node]


def scene_walk(gltf: GltfFile) -> list[tuple[int, dict, np.ndarray]]:
    """(node index, node, world transform) of every node of the scene drawn, depth first: ``scene``, else
    scene 0, else every root node."""
    nodes = gltf.items("nodes")
    scenes = gltf.items("scenes")
    if scenes:
        index = gltf.doc.get("scene", 0)
        roots = gltf.item("scenes", index, "the file's 'scene'").get("nodes", [])
        where = f"scene {index}"
    else:
        children = {c for n in nodes if isinstance(n, dict) for c in (n.get("children") or []) if isinstance(c, int)}
        roots, where = [i for i in range(len(nodes)) if i not in children], "the root nodes"
    if not isinstance(roots, list):
        raise gltf.fail(f"{where}: 'nodes' is not a list; the file is corrupt")
    found: list[tuple[int, dict, np.ndarray]] = []
    stack = [(root, np.identity(4), (), where) for root in reversed(roots)]
    while stack:
        index, parent, ancestors, referrer = stack.pop()
        node = gltf.item("nodes", index, referrer)
        if index in ancestors:
            raise gltf.fail(f"node {index} is its own ancestor (a cycle in 'children'); the file is corrupt")
        name = f"node {index}" + (f" '{node['name']}'" if isinstance(node.get("name"), str) else "")
        world = parent @ _node_matrix(gltf, node, name)
        if "mesh" in node:
            gltf.item("meshes", node["mesh"], name)
        found.append((index, node, world))
        children = node.get("children", [])
        if not isinstance(children, list):
            raise gltf.fail(f"{name}: 'children' is not a list; the file is corrupt")
        for child in reversed(children):
            stack.append((child, world, ancestors + (index,), name))
    return found


def _triangles(gltf: GltfFile, primitive: dict, vertex_count: int, where: str) -> np.ndarray | None:
    """The primitive's triangles as (M, 3) vertex indices; None for points and lines."""
    mode = primitive.get("mode", TRIANGLES)
    if isinstance(mode, bool) or not isinstance(mode, int) or mode not in MODE_NAMES:
        raise gltf.fail(f"{where}: mode {mode!r:.20} is not a glTF primitive mode (0 to 6); the file is corrupt")
    if mode < TRIANGLES:
        return None
    if "indices" in primitive:
        values, spec = gltf.accessor(primitive["indices"], f"{where} indices")
        if spec["componentType"] not in (5121, 5123, 5125) or values.shape[1] != 1:
            raise gltf.fail(f"{where}: its indices (accessor {primitive['indices']}) must be SCALAR unsigned "
                            "bytes, shorts or ints")
        order = values[:, 0].astype(np.int64)
        if order.size and int(order.max()) >= vertex_count:
            raise gltf.fail(f"{where}: index {int(order.max())} is past its {vertex_count} vertices; the file is corrupt")
    else:
        order = np.arange(vertex_count, dtype=np.int64)
    if mode == TRIANGLES:
        usable = len(order) // 3 * 3
        return order[:usable].reshape(-1, 3)
    if len(order) < 3:
        return np.zeros((0, 3), np.int64)
    k = np.arange(len(order) - 2)
    if mode == TRIANGLE_STRIP:  # the spec's p_i = (v_i, v_(i+1+i%2), v_(i+2-i%2)): all wind the same way
        odd = k % 2
        return np.stack([order[k], order[k + 1 + odd], order[k + 2 - odd]], axis=1)
    return np.stack([order[k + 1], order[k + 2], np.full_like(k, order[0])], axis=1)  # fan, the spec's order


def _texture_infos(material: dict) -> list[tuple[str, dict]]:
    pbr = material.get("pbrMetallicRoughness") if isinstance(material.get("pbrMetallicRoughness"), dict) else {}
    infos = [("baseColorTexture", pbr.get("baseColorTexture")), ("normalTexture", material.get("normalTexture")),
             ("occlusionTexture", material.get("occlusionTexture"))]
    return [(name, info) for name, info in infos if isinstance(info, dict)]


def texture_coordinates(gltf: GltfFile, material: dict | None, where: str) -> tuple[int, dict | None]:
    """The TEXCOORD set and the KHR_texture_transform the material's maps share; a material whose maps
    use different ones is refused by name (dermis places every map with one set of UVs)."""
    if material is None:
        return 0, None
    sets, transforms = set(), []
    for name, info in _texture_infos(material):
        transform = (info.get("extensions") or {}).get("KHR_texture_transform") if isinstance(
            info.get("extensions"), dict) else None
        uv_set = info.get("texCoord", 0)
        if isinstance(transform, dict) and "texCoord" in transform:
            uv_set = transform["texCoord"]
        if isinstance(uv_set, bool) or not isinstance(uv_set, int) or uv_set < 0:
            raise gltf.fail(f"{where}: {name}.texCoord is {uv_set!r:.20}, not a texture coordinate set")
        sets.add(uv_set)
        transforms.append(transform if isinstance(transform, dict) else None)
    if len(sets) > 1:
        raise gltf.fail(f"{where}: its maps use texture coordinate sets {sorted(sets)}; dermis places every map with "
                        "one set (bake them onto one UV layout)")
    if any(t != transforms[0] for t in transforms):
        raise gltf.fail(f"{where}: its maps use different KHR_texture_transform offsets, rotations or scales; "
                        "dermis places every map with one (bake them onto one UV layout)")
    return (sets.pop() if sets else 0), (transforms[0] if transforms else None)


def apply_texture_transform(gltf: GltfFile, uv: np.ndarray, transform: dict | None, where: str) -> np.ndarray:
    """KHR_texture_transform: uv' = translation x rotation x scale x (u, v, 1), the extension's order. The
    rotation is u' = cos u + sin v, v' = -sin u + cos v: what the extension's example (offset (0, 1), 90
    degrees, scale 0.5: the lower-left quadrant) and Khronos' sample viewer do; its GLSL, read as GLSL's
    column-major mat3, would turn the other way."""
    if not transform:
        return uv
    offset = gltf.numbers(transform, "offset", 2, where, [0.0, 0.0])
    scale = gltf.numbers(transform, "scale", 2, where, [1.0, 1.0])
    angle = gltf.number(transform, "rotation", where, 0.0)
    c, s = np.cos(angle), np.sin(angle)
    scaled = uv * scale
    rotated = np.stack([c * scaled[:, 0] + s * scaled[:, 1], -s * scaled[:, 0] + c * scaled[:, 1]], axis=1)
    return rotated + offset


def node_name(index: int, node: dict) -> str:
    """How an error names a node: its index, and its name where it has one."""
    return f"node {index}" + (f" '{node['name']}'" if isinstance(node.get("name"), str) else "")


def _primitive_name(gltf: GltfFile, mesh_index: int, p: int) -> str:
    mesh = gltf.item("meshes", mesh_index, "a node")
    label = f"mesh '{mesh['name']}'" if isinstance(mesh.get("name"), str) and mesh["name"] else f"mesh {mesh_index}"
    return f"{label}, primitive {p}"


def read_gltf_mesh(gltf: GltfFile) -> GltfMesh:
    """Every triangle primitive with UVs of the file's scene, merged into one mesh in world space."""
    path = gltf.path
    notices: list[str] = []
    _check_extensions(gltf, notices)
    walked = scene_walk(gltf)
    instances = [(index, node["mesh"], world) for index, node, world in walked if "mesh" in node]
    if not instances:
        raise gltf.fail("the scene holds no mesh (no node refers to one); export the head as a mesh with UVs")
    material_index, uv_set, uv_transform = "unset", 0, None
    parts, origins, without_uv, skipped_modes = [], [], [], set()
    for node_index, mesh_index, world in instances:
        primitives = gltf.item("meshes", mesh_index, "a node").get("primitives")
        if not isinstance(primitives, list) or not primitives:
            raise gltf.fail(f"{_primitive_name(gltf, mesh_index, 0).rsplit(',', 1)[0]} has no primitives; "
                            "the file is corrupt")
        for p, primitive in enumerate(primitives):
            where = _primitive_name(gltf, mesh_index, p)
            if not isinstance(primitive, dict):
                raise gltf.fail(f"{where} is not an object; the file is corrupt")
            attributes = primitive.get("attributes")
            if not isinstance(attributes, dict) or "POSITION" not in attributes:
                raise gltf.fail(f"{where} has no POSITION attribute; the file is corrupt")
            if primitive.get("extensions") and isinstance(primitive["extensions"], dict):
                for name in primitive["extensions"]:
                    if name in ("KHR_draco_mesh_compression", "EXT_meshopt_compression"):
                        raise gltf.fail(f"{where} is compressed with {name}, which dermis does not read "
                                        "(decompress it, for example with gltf-transform)")
            material = None
            if "material" in primitive:
                material = gltf.item("materials", primitive["material"], where)
            mode = primitive.get("mode", TRIANGLES)
            if isinstance(mode, int) and mode in (0, 1, 2, 3):
                skipped_modes.add(MODE_NAMES[mode])
                continue
            if material_index == "unset":
                uv_set, uv_transform = texture_coordinates(gltf, material, f"{where}'s material")
            if f"TEXCOORD_{uv_set}" not in attributes:
                without_uv.append(where)
                continue
            part = _read_primitive(gltf, primitive, attributes, uv_set, world, where)
            if part is None:
                skipped_modes.add(MODE_NAMES[mode])
                continue
            if material_index == "unset":
                material_index = primitive.get("material")
            elif primitive.get("material") != material_index:
                notices.append(f"{path}: {where} has another material; the first primitive's maps are used for all")
            parts.append(part)
            origins.append(GltfPart(node_index, mesh_index, p, len(part[0]), len(part[3]), world))
    if not parts:
        if without_uv:
            raise gltf.fail(f"{without_uv[0]}: no TEXCOORD_{uv_set}; dermis needs UVs for its maps "
                            "(unwrap the mesh first, for example with Blender's Smart UV Project or xatlas)")
        raise gltf.fail(f"the scene holds no triangles (only {', '.join(sorted(skipped_modes))}); "
                        "export the head as a triangle mesh")
    if without_uv:
        notices.append(f"{path}: {len(without_uv)} primitive(s) without TEXCOORD_{uv_set} left out "
                       f"({without_uv[0]}{', ...' if len(without_uv) > 1 else ''})")
    if skipped_modes:
        notices.append(f"{path}: primitives of mode {', '.join(sorted(skipped_modes))} left out (dermis draws triangles)")
    if len(parts) > 1:
        notices.append(f"{path}: {len(parts)} primitives merged into one mesh")
    material = None if material_index in ("unset", None) else gltf.item("materials", material_index, "a primitive")
    merged = _merge(gltf, parts, material, uv_set, uv_transform, notices)
    merged.parts, merged.scene_nodes = origins, frozenset(index for index, _, _ in walked)
    return merged


def _read_primitive(gltf: GltfFile, primitive: dict, attributes: dict, uv_set: int, world: np.ndarray, where: str):
    positions = gltf.floats(attributes["POSITION"], f"{where} POSITION", (3,), POSITION_TYPES)
    count = len(positions)
    uv = gltf.floats(attributes[f"TEXCOORD_{uv_set}"], f"{where} TEXCOORD_{uv_set}", (2,), UV_TYPES)
    normals = None
    if "NORMAL" in attributes:
        normals = gltf.floats(attributes["NORMAL"], f"{where} NORMAL", (3,), NORMAL_TYPES)
    for name, values in (("TEXCOORD", uv), ("NORMAL", normals)):
        if values is not None and len(values) != count:
            raise gltf.fail(f"{where}: its {name} accessor has {len(values)} elements where POSITION has {count}; "
                            "the file is corrupt")
    triangles = _triangles(gltf, primitive, count, where)
    if triangles is None:
        return None
    linear = world[:3, :3]
    scale = np.linalg.svd(linear, compute_uv=False)
    if not scale.min() > 1e-12 * max(scale.max(), 1e-300):
        raise gltf.fail(f"{where}: its node's transform scales the mesh to nothing (a scale of 0); fix the node's scale")
    if np.linalg.det(linear) < 0:  # a mirroring transform turns the winding round (the spec's rule)
        triangles = triangles[:, ::-1]
    positions = positions @ linear.T + world[:3, 3]
    if normals is not None:
        with np.errstate(all="ignore"):
            normals = normals @ np.linalg.inv(linear)
    return positions, normals, uv, triangles


def _merge(gltf: GltfFile, parts, material, uv_set, uv_transform, notices) -> GltfMesh:
    offsets = np.cumsum([0] + [len(p[0]) for p in parts])[:-1]
    normals = None if any(p[1] is None for p in parts) else np.concatenate([p[1] for p in parts])
    uv = np.concatenate([p[2] for p in parts])
    uv = apply_texture_transform(gltf, uv, uv_transform, "the material's KHR_texture_transform")
    return GltfMesh(
        positions=np.concatenate([p[0] for p in parts]),
        normals=normals,
        uvs=uv,
        indices=np.concatenate([p[3] + offset for p, offset in zip(parts, offsets)]),
        double_sided=bool(material.get("doubleSided", False)) if material else False,
        material=material,
        uv_set=uv_set,
        uv_transform=uv_transform,
        notices=notices,
    )


def _check_extensions(gltf: GltfFile, notices: list[str]) -> None:
    required = gltf.doc.get("extensionsRequired", [])
    used = gltf.doc.get("extensionsUsed", [])
    for name in required if isinstance(required, list) else []:
        if not isinstance(name, str):
            raise gltf.fail(f"extensionsRequired holds {name!r:.30}, not an extension's name; the file is corrupt")
        if name not in EXTENSIONS_READ and name not in EXTENSIONS_IGNORED:
            raise gltf.fail(f"the file requires {name!s:.60}, which dermis does not read "
                            "(export it without that extension)")
    for name in used if isinstance(used, list) else []:
        if isinstance(name, str) and name in EXTENSIONS_IGNORED:
            notices.append(f"{gltf.path}: {name} is ignored: dermis does not draw {EXTENSIONS_IGNORED[name]}")
