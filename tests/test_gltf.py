"""glTF 2.0 as files come: each feature of the format read (the same grid stored another way loads as the
plain one), each kind of damaged or unreadable file refused with one line in the format's words."""

from __future__ import annotations

import base64
import json
import math

import numpy as np
import pytest

from dermis.errors import DermisError
from dermis.scene.loaders import load_mesh
from gltf_corpus import GRID_POSITIONS, GRID_UVS, Gltf, leaves, png_bytes, refused, textured_grid


def _load(path, **kwargs):
    notices: list[str] = []
    mesh, maps = load_mesh(path, notices=notices, **kwargs)
    return mesh, maps, notices


def _triangles(mesh) -> set:
    """The triangles as corner positions, each rotated to start at its smallest corner (winding kept)."""
    found = set()
    for tri in mesh.indices:
        corners = [tuple(np.round(mesh.positions[i], 5)) for i in tri]
        k = corners.index(min(corners))
        found.add(tuple(corners[k:] + corners[:k]))
    return found


def _plain(tmp_path):
    return _load(textured_grid().write(tmp_path / "plain.glb"))[0]




# --- features ------------------------------------------------------------------------------------
@pytest.mark.parametrize("buffer", ["glb", "file", "data"])
def test_the_grid_in_a_glb_beside_a_bin_or_in_a_data_uri(tmp_path, buffer):
    path = textured_grid().write(tmp_path / ("grid.glb" if buffer == "glb" else "grid.gltf"), buffer=buffer)
    mesh, maps, notices = _load(path)
    assert mesh.vertex_count == 9 and mesh.triangle_count == 8 and not notices
    np.testing.assert_allclose(mesh.positions, GRID_POSITIONS, atol=1e-7)
    np.testing.assert_allclose(mesh.uvs, GRID_UVS, atol=1e-7)  # glTF's top-left origin is dermis' own
    assert maps["color"].color_space == "srgb" and tuple(maps["color"].data[0, 0]) == (200, 120, 90)
    np.testing.assert_allclose(mesh.normals, [[0, 0, 1]] * 9, atol=1e-6)  # none in the file: made smooth
    assert np.allclose(mesh.tangents[:, :3], [1, 0, 0], atol=1e-6)  # none in the file: made (MikkTSpace)


def test_node_hierarchy_with_matrix_and_trs(tmp_path):
    g = textured_grid()
    g.doc["scenes"][0]["nodes"] = []
    child = 0  # the grid's node, now a child
    g.doc["nodes"][child].update({"rotation": [0, 0, math.sin(math.pi / 4), math.cos(math.pi / 4)],
                                  "scale": [2, 2, 2]})  # 90 degrees about z, doubled
    g.node({"matrix": [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0.5, 0, 0, 1], "children": [child]}, root=True)
    mesh, _, _ = _load(g.write(tmp_path / "nodes.glb"))
    expected = np.stack([-2 * GRID_POSITIONS[:, 1] + 0.5, 2 * GRID_POSITIONS[:, 0], GRID_POSITIONS[:, 2]], axis=1)
    np.testing.assert_allclose(mesh.positions, expected, atol=1e-6)


def test_several_meshes_and_primitives_are_merged_and_said(tmp_path):
    g = textured_grid()
    material = g.doc["meshes"][0]["primitives"][0]["material"]
    g.mesh(g.primitive(positions=GRID_POSITIONS + [0, 0, 0.3], material=material),
           g.primitive(positions=GRID_POSITIONS + [0, 0, 0.6], material=material), name="more")
    mesh, maps, notices = _load(g.write(tmp_path / "parts.glb"))
    assert mesh.vertex_count == 27 and mesh.triangle_count == 24 and "color" in maps
    assert any("3 primitives merged" in n for n in notices)


def _strip_and_fan(g: Gltf):
    """The grid's first row of two quads as a strip, and a fan round its centre vertex 4."""
    strip = np.array([0, 3, 1, 4, 2, 5], np.uint16)  # triangles (0 3 1) (1 3 4)... as the list has them
    fan = np.array([4, 1, 0, 3, 6, 7, 8, 5, 2, 1], np.uint16)
    material = {"material": g.doc["meshes"][0]["primitives"][0]["material"]} if g.doc["meshes"] else {}
    return [g.primitive(triangles=strip, mode=5, **material), g.primitive(triangles=fan, mode=6, **material)]


def _facing_z(mesh) -> bool:
    tri = mesh.positions[mesh.indices]
    return bool((np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])[:, 2] > 0).all())


def test_triangle_strips_and_fans_become_triangles_wound_as_the_list(tmp_path):
    plain = _plain(tmp_path)
    g = Gltf()
    strip, fan = _strip_and_fan(g)
    g.mesh(strip, name="strip")
    strip_mesh, _, _ = _load(g.write(tmp_path / "strip.glb"))
    assert strip_mesh.triangle_count == 4 and _triangles(strip_mesh) <= _triangles(plain)
    g = Gltf()
    g.mesh(_strip_and_fan(g)[1], name="fan")
    fan_mesh, _, _ = _load(g.write(tmp_path / "fan.glb"))
    assert fan_mesh.triangle_count == 8 and _facing_z(fan_mesh) and _facing_z(strip_mesh)


def test_a_mirroring_node_turns_the_winding_round(tmp_path):
    g = textured_grid()
    g.doc["nodes"][0]["scale"] = [-1, 1, 1]
    mesh, _, _ = _load(g.write(tmp_path / "mirrored.glb"))
    assert _facing_z(mesh)  # still facing +z, the side it faced before the mirror


def test_sparse_accessor_moves_the_vertices_it_lists(tmp_path):
    g = textured_grid()
    moved = g.primitive()
    indices = g.view(np.array([4, 8], np.uint16).tobytes())
    values = g.view(np.array([[0, 0, 0.05], [0.1, -0.1, 0.02]], np.float32).tobytes())
    position = moved["attributes"]["POSITION"]
    g.doc["accessors"][position]["sparse"] = {"count": 2, "indices": {"bufferView": indices, "componentType": 5123},
                                              "values": {"bufferView": values}}
    g.doc["meshes"][0]["primitives"] = [dict(moved, material=0)]
    mesh, _, _ = _load(g.write(tmp_path / "sparse.glb"))
    expected = GRID_POSITIONS.copy()
    expected[4], expected[8] = (0, 0, 0.05), (0.1, -0.1, 0.02)
    np.testing.assert_allclose(mesh.positions, expected, atol=1e-7)


def test_sparse_accessor_without_a_buffer_view_starts_from_zeros(tmp_path):
    g = textured_grid()
    primitive = g.doc["meshes"][0]["primitives"][0]
    offsets = g.accessor(np.zeros((9, 3), np.float32), stored=False, sparse={
        "count": 9, "indices": {"bufferView": g.view(np.arange(9, dtype=np.uint8).tobytes()), "componentType": 5121},
        "values": {"bufferView": g.view(GRID_POSITIONS.tobytes())}})
    primitive["attributes"]["POSITION"] = offsets
    mesh, _, _ = _load(g.write(tmp_path / "sparse-zeros.glb"))
    np.testing.assert_allclose(mesh.positions, GRID_POSITIONS, atol=1e-7)


def test_quantized_attributes_read_as_the_spec_maps_them(tmp_path):
    """KHR_mesh_quantization: int16 positions scaled by the node, normalized uint16 UVs and int8 normals."""
    g = textured_grid()
    g.doc["extensionsUsed"] = g.doc["extensionsRequired"] = ["KHR_mesh_quantization"]
    primitive = g.doc["meshes"][0]["primitives"][0]
    primitive["attributes"]["POSITION"] = g.accessor(np.rint(GRID_POSITIONS * 1000).astype(np.int16))
    primitive["attributes"]["TEXCOORD_0"] = g.accessor(np.rint(GRID_UVS * 65535).astype(np.uint16), normalized=True)
    primitive["attributes"]["NORMAL"] = g.accessor(np.tile(np.array([0, 0, 127, 0], np.int8), (9, 1))[:, :3].copy(),
                                                   normalized=True)
    g.doc["nodes"][0]["scale"] = [0.001, 0.001, 0.001]
    mesh, _, notices = _load(g.write(tmp_path / "quantized.glb"))
    np.testing.assert_allclose(mesh.positions, GRID_POSITIONS, atol=1e-6)
    np.testing.assert_allclose(mesh.uvs, GRID_UVS, atol=1e-4)  # 0.5 is 32768 / 65535
    np.testing.assert_allclose(mesh.normals, [[0, 0, 1]] * 9, atol=1e-6)


def test_interleaved_attributes_with_a_byte_stride(tmp_path):
    g = textured_grid()
    interleaved = np.concatenate([GRID_POSITIONS, GRID_UVS], axis=1).astype(np.float32)  # 20 bytes a vertex
    padded = np.zeros((9, 6), np.float32)
    padded[:, :5] = interleaved  # a stride of 24: a multiple of 4 with a gap
    view = g.view(padded.tobytes(), stride=24)
    primitive = g.doc["meshes"][0]["primitives"][0]
    primitive["attributes"]["POSITION"] = g.accessor(GRID_POSITIONS, view=view)
    primitive["attributes"]["TEXCOORD_0"] = g.accessor(GRID_UVS, view=view, offset=12)
    mesh, _, _ = _load(g.write(tmp_path / "interleaved.glb"))
    np.testing.assert_allclose(mesh.positions, GRID_POSITIONS, atol=1e-7)
    np.testing.assert_allclose(mesh.uvs, GRID_UVS, atol=1e-7)


def test_unused_and_named_objects_change_nothing(tmp_path):
    g = textured_grid()
    g.accessor(np.ones((5, 4), np.float32), name="unused")
    g.doc["nodes"].append({"name": "an empty node", "translation": [9, 9, 9]})
    g.doc["cameras"] = [{"type": "perspective", "perspective": {"yfov": 0.8, "znear": 0.01}}]
    g.doc["samplers"] = [{"wrapS": 33071}]
    g.doc["extras"] = {"author": "tests"}
    mesh, _, notices = _load(g.write(tmp_path / "unused.glb"))
    np.testing.assert_allclose(mesh.positions, GRID_POSITIONS, atol=1e-7)
    assert not notices


def test_a_second_uv_set_named_by_the_textures(tmp_path):
    g = textured_grid()
    primitive = g.doc["meshes"][0]["primitives"][0]
    second = GRID_UVS * 0.5 + 0.25
    primitive["attributes"]["TEXCOORD_1"] = g.accessor(second.astype(np.float32))
    g.doc["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]["texCoord"] = 1
    mesh, _, _ = _load(g.write(tmp_path / "uv1.glb"))
    np.testing.assert_allclose(mesh.uvs, second, atol=1e-7)


def test_texture_transform_is_applied_to_the_uvs(tmp_path):
    g = textured_grid()
    g.doc["extensionsUsed"] = ["KHR_texture_transform"]
    transform = {"offset": [0.5, 0.0], "rotation": math.pi / 2, "scale": [2.0, 1.0]}
    g.doc["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]["extensions"] = {"KHR_texture_transform": transform}
    mesh, _, _ = _load(g.write(tmp_path / "transform.glb"))
    u, v = GRID_UVS[:, 0] * 2.0, GRID_UVS[:, 1]  # scaled, then rotated by +90 degrees, then offset (the spec's order)
    expected = np.stack([v + 0.5, -u], axis=1)
    np.testing.assert_allclose(mesh.uvs, expected, atol=1e-6)


@pytest.mark.parametrize("extension", ["KHR_materials_clearcoat", "KHR_materials_variants"])
def test_material_extensions_ignored_with_a_notice(tmp_path, extension):
    g = textured_grid()
    g.doc["extensionsUsed"] = [extension]
    g.doc["materials"][0]["extensions"] = {extension: {}}
    mesh, maps, notices = _load(g.write(tmp_path / "ext.glb"))
    assert mesh.triangle_count == 8 and "color" in maps
    assert any(extension in n and "ignored" in n for n in notices), notices


def test_normal_and_occlusion_maps_with_their_colour_spaces(tmp_path):
    g = textured_grid()
    normal, occlusion = g.texture(png_bytes((128, 128, 255))), g.texture(png_bytes((77, 0, 0)), embed="data")
    g.doc["materials"][0].update(normalTexture={"index": normal}, occlusionTexture={"index": occlusion})
    _, maps, _ = _load(g.write(tmp_path / "maps.glb"))
    assert maps["normal"].color_space == "linear" and tuple(maps["normal"].data[0, 0]) == (128, 128, 255)
    assert maps["ao"].data.shape[2] == 1 and maps["ao"].data[0, 0, 0] == 77  # occlusion is the red channel


def test_base_colour_factor_tints_the_texture_or_is_the_colour_alone(tmp_path):
    g = textured_grid(color=(255, 255, 255))
    g.doc["materials"][0]["pbrMetallicRoughness"]["baseColorFactor"] = [0.5, 1.0, 1.0, 1.0]
    _, maps, _ = _load(g.write(tmp_path / "tint.glb"))
    assert tuple(maps["color"].data[0, 0]) == (188, 255, 255)  # 0.5 in linear light is 188 in sRGB
    g = Gltf()
    g.mesh(g.primitive(material=g.material(pbrMetallicRoughness={"baseColorFactor": [0.8, 0.8, 0.8, 1]})))
    _, maps, _ = _load(g.write(tmp_path / "factor.glb"))
    assert maps["color"].data.shape == (1, 1, 3) and tuple(maps["color"].data[0, 0]) == (231, 231, 231)


def test_primitives_without_uvs_beside_ones_with_them_are_left_out_and_said(tmp_path):
    g = textured_grid()
    g.mesh(g.primitive(uvs=None), name="eyes")
    mesh, _, notices = _load(g.write(tmp_path / "eyes.glb"))
    assert mesh.triangle_count == 8 and any("without TEXCOORD_0" in n and "'eyes'" in n for n in notices)


def test_points_and_lines_are_left_out_and_said(tmp_path):
    g = textured_grid()
    g.doc["meshes"][0]["primitives"].append(g.primitive(mode=1, triangles=np.array([0, 1], np.uint16)))
    mesh, _, notices = _load(g.write(tmp_path / "lines.glb"))
    assert mesh.triangle_count == 8 and any("LINES" in n for n in notices)


def test_a_file_with_no_scenes_draws_its_root_nodes(tmp_path):
    g = textured_grid()
    del g.doc["scenes"], g.doc["scene"]
    mesh, _, _ = _load(g.write(tmp_path / "noscene.glb"))
    assert mesh.triangle_count == 8


def test_the_tangents_made_follow_the_gltf_normal_map_convention(tmp_path):
    """glTF's normal maps are +Y up in the image (OpenGL's): a bitangent w cross(N, T) pointing to decreasing v."""
    mesh, _, _ = _load(textured_grid().write(tmp_path / "t.glb"))
    bitangent = mesh.tangents[:, 3:4] * np.cross(mesh.normals, mesh.tangents[:, :3])
    # v grows downwards in the grid (y falls as v rises): the bitangent points up (+y)
    assert np.allclose(bitangent, [0, 1, 0], atol=1e-6)


# --- refusals ------------------------------------------------------------------------------------
def _set(path, value):
    """A patch of the textured grid's JSON: ``path`` (keys and list positions) set to ``value``."""
    def patch(doc):
        target = doc
        for key in path[:-1]:
            target = target[key]
        target[path[-1]] = value
    return patch


@pytest.mark.parametrize("patch, needles", [
    (_set(("accessors", 0, "count"), 12), ["accessor 0: 12 elements do not fit bufferView 1 (108 bytes)"]),
    (_set(("meshes", 0, "primitives", 0, "extensions"), {"KHR_draco_mesh_compression": {"bufferView": 0}}),
     ["mesh 'grid', primitive 0 is compressed with KHR_draco_mesh_compression"]),
    (_set(("meshes", 0, "primitives"), [True]), ["mesh 'grid', primitive 0 is not an object"]),
    (_set(("meshes", 0, "primitives", 0, "attributes", "POSITION"), 99), ["refers to accessor 99, which does not exist"]),
    (_set(("nodes", 0, "children"), [0]), ["node 0 is its own ancestor"]),
    (_set(("materials", 0, "normalTexture"), {"index": 0, "texCoord": 1}), ["texture coordinate sets [0, 1]"]),
    (_set(("accessors", 0, "componentType"), 5130), ["accessor 0: componentType 5130 is not one of glTF's"]),
    (_set(("textures", 0), {"extensions": {"KHR_texture_basisu": {"source": 0}}}), ["KHR_texture_basisu", "does not read"]),
    (_set(("images",), [{"uri": "data:image/png;base64"}]), ["image 0: its data: URI has no ','"]),
])
def test_a_damaged_or_unreadable_document(tmp_path, patch, needles):
    g = textured_grid()
    patch(g.doc)
    refused(g.write(tmp_path / "a.glb"), *needles)


def test_no_texcoord_0(tmp_path):
    g = Gltf()
    g.mesh(g.primitive(uvs=None), name="head")
    refused(g.write(tmp_path / "a.glb"), "mesh 'head', primitive 0: no TEXCOORD_0", "unwrap the mesh first")


def test_buffer_file_missing(tmp_path):
    path = textured_grid().write(tmp_path / "head.gltf", buffer="file")
    (tmp_path / "head.bin").unlink()
    refused(path, "buffer 0: 'head.bin' not found beside the file")


def test_buffer_with_no_data(tmp_path):
    g = textured_grid()
    doc = dict(g.doc, buffers=[{"byteLength": len(g.blob)}])
    path = tmp_path / "empty.gltf"
    path.write_text(json.dumps(doc))
    refused(path, "buffer 0 has no uri", "data is missing")


def test_truncated_buffer(tmp_path):
    path = textured_grid().write(tmp_path / "short.gltf", buffer="file")
    bin_path = tmp_path / "short.bin"
    bin_path.write_bytes(bin_path.read_bytes()[:50])
    refused(path, "buffer 0 holds 50 bytes where the file says", "truncated")


@pytest.mark.parametrize("extension", ["EXT_meshopt_compression", "KHR_draco_mesh_compression"])
def test_required_extension_not_read(tmp_path, extension):
    g = textured_grid()
    g.doc["extensionsUsed"] = g.doc["extensionsRequired"] = [extension]
    refused(g.write(tmp_path / "a.glb"), f"the file requires {extension}, which dermis does not read")


def test_an_index_past_the_vertices(tmp_path):
    g = textured_grid()
    g.doc["meshes"][0]["primitives"][0]["indices"] = g.accessor(np.array([[0], [1], [42]], np.uint16))
    refused(g.write(tmp_path / "a.glb"), "index 42 is past its 9 vertices")


def test_gltf_1_is_refused_by_version(tmp_path):
    g = textured_grid()
    g.doc["asset"]["version"] = "1.0"
    path = tmp_path / "old.gltf"
    g.write(path, buffer="data")
    refused(path, "the file is glTF 1.0; dermis reads glTF 2.0")


def test_an_image_that_is_not_one(tmp_path):
    g = textured_grid()
    g.doc["images"] = [{"uri": "data:image/png;base64," + base64.b64encode(b"not a png").decode()}]
    refused(g.write(tmp_path / "a.glb"), "image 0", "cannot be decoded")


def test_a_normalized_float_in_the_indices(tmp_path):
    g = textured_grid()
    g.doc["meshes"][0]["primitives"][0]["indices"] = g.accessor(np.zeros((3, 1), np.float32))
    refused(g.write(tmp_path / "a.glb"), "indices", "must be SCALAR unsigned")


def test_an_unquantized_file_with_integer_positions(tmp_path):
    g = textured_grid()
    g.doc["meshes"][0]["primitives"][0]["attributes"]["NORMAL"] = g.accessor(np.zeros((9, 3), np.uint8))
    refused(g.write(tmp_path / "a.glb"), "NORMAL", "UNSIGNED_BYTE")


@pytest.mark.parametrize("seed", range(150))
def test_fuzzed_documents_end_in_one_line(tmp_path, seed):
    """A valid file with one value anywhere swapped for a wrong type, a negative or a huge number: it loads,
    or it is refused in one line; never a Python error."""
    rng = np.random.default_rng(seed)
    g = textured_grid()
    g.doc["meshes"][0]["primitives"] = _strip_and_fan(g) + g.doc["meshes"][0]["primitives"]
    places = [place for place in leaves(g.doc) if place[0][0] != "buffers"]  # the writer fills the buffer in
    path, _ = places[rng.integers(len(places))]
    target = g.doc
    for key in path[:-1]:
        target = target[key]
    target[path[-1]] = [True, -1, 1e30, "x", None, {}, [], 2 ** 40][rng.integers(8)]
    file = g.write(tmp_path / "fuzz.glb")
    try:
        load_mesh(file)
    except DermisError as exc:
        assert "\n" not in str(exc) and str(file) in str(exc)


# --- pictures --------------------------------------------------------------------------------------
def _render_file(ctx, path, size=(64, 64)):
    from dermis.render.renderer import Renderer
    from dermis.scene.scene import load_scene

    scene = load_scene(path, units_per_meter=1.0)
    with Renderer(scene, size=size, samples=0, ctx=ctx) as renderer:
        return renderer.render(layer="diffuse", encoding="linear")


def _two_colour_grid(**node) -> Gltf:
    g = Gltf()
    texture = g.texture(png_bytes(color=(40, 40, 230), size=(16, 16), left=(230, 40, 40)))
    g.mesh(g.primitive(material=g.material(pbrMetallicRoughness={"baseColorTexture": {"index": texture}})),
           node=node or None)
    return g


@pytest.mark.parametrize("variant", ["plain", "strips-and-fans", "quantized", "gltf+bin", "mirrored"])
def test_each_way_of_storing_the_grid_renders_its_texture_where_it_belongs(ctx, tmp_path, variant):
    """The texture's red left half lands on the grid's left (-x) on screen, its blue right half on the right."""
    g = _two_colour_grid(**({"scale": [-1, 1, 1]} if variant == "mirrored" else {}))
    primitive = g.doc["meshes"][0]["primitives"][0]
    if variant == "strips-and-fans":
        fan = np.array([4, 1, 0, 3, 6, 7, 8, 5, 2, 1], np.uint16)
        g.doc["meshes"][0]["primitives"] = [g.primitive(triangles=fan, mode=6, material=primitive["material"])]
    if variant == "quantized":
        g.doc["extensionsUsed"] = g.doc["extensionsRequired"] = ["KHR_mesh_quantization"]
        primitive["attributes"]["POSITION"] = g.accessor(np.rint(GRID_POSITIONS * 1000).astype(np.int16))
        primitive["attributes"]["TEXCOORD_0"] = g.accessor(np.rint(GRID_UVS * 255).astype(np.uint8), normalized=True)
        g.doc["nodes"][0]["scale"] = [0.001, 0.001, 0.001]
    path = g.write(tmp_path / ("grid.gltf" if variant == "gltf+bin" else "grid.glb"),
                   buffer="file" if variant == "gltf+bin" else "glb")
    image = _render_file(ctx, path)
    covered = image[..., 3] > 0.99
    assert covered.mean() > 0.2, covered.mean()
    columns = np.nonzero(covered.any(axis=0))[0]
    middle = (columns.min() + columns.max()) // 2
    left, right = image[:, :middle][covered[:, :middle]], image[:, middle + 1:][covered[:, middle + 1:]]
    # the mirror puts u = 0 on +x: red on the right
    red_side, blue_side = (right, left) if variant == "mirrored" else (left, right)
    assert red_side[:, 0].mean() > 2 * red_side[:, 2].mean() and blue_side[:, 2].mean() > 2 * blue_side[:, 0].mean()
