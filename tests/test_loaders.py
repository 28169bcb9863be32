"""Mesh and scene loading: head files (the default head's always, the real scan's where ../shared has it), OBJ
variants, conventions, and bad input."""

from __future__ import annotations

import numpy as np
import pytest

from dermis.errors import DermisError
from dermis.scene.loaders import load_mesh
from dermis.scene.scene import MapRequest, load_scene
from dermis.scene.tangents import compute_tangents


def _raw_gltf_uvs(path):
    import pygltflib

    g = pygltflib.GLTF2().load(str(path))
    acc = g.accessors[g.meshes[0].primitives[0].attributes.TEXCOORD_0]
    view = g.bufferViews[acc.bufferView]
    offset = (view.byteOffset or 0) + (acc.byteOffset or 0)
    return np.frombuffer(g.binary_blob(), np.float32, acc.count * 2, offset).reshape(-1, 2)


def test_real_head_counts_and_axes(lps_paths):
    mesh, embedded = load_mesh(lps_paths["mesh"], "bottom-left")
    assert mesh.vertex_count == 9279 and mesh.triangle_count == 17684
    # its material has no texture, only a base colour factor: a colour map of that one texel
    assert list(embedded) == ["color"] and embedded["color"].data.shape == (1, 1, 3)
    lo, hi = mesh.bounds()
    np.testing.assert_allclose(hi, [4.276, 3.973, 2.590], atol=0.01)
    np.testing.assert_allclose(np.linalg.norm(mesh.normals, axis=1), 1.0, atol=1e-5)


def _head_mesh_file(request, source):
    """The default head's GLB (always), or the scan's (where ../shared has it)."""
    return request.getfixturevalue("head_files" if source == "default" else "lps_paths")["mesh"]


@pytest.mark.parametrize("source", ["default", "lee-perry-smith"])
def test_uv_convention_against_raw_accessor(request, source):
    """bottom-left: internal (top-left) v = 1 - raw v; top-left keeps the raw value."""
    path = _head_mesh_file(request, source)
    raw = _raw_gltf_uvs(path)
    flipped, _ = load_mesh(path, "bottom-left")
    kept, _ = load_mesh(path, "top-left")
    np.testing.assert_allclose(flipped.uvs[:, 0], raw[:, 0], atol=1e-6)
    np.testing.assert_allclose(flipped.uvs[:, 1], 1.0 - raw[:, 1], atol=1e-6)
    np.testing.assert_allclose(kept.uvs, raw, atol=1e-6)


def test_real_head_lips_land_on_red_texels(lps_paths):
    """The vertices around the mouth must sample the lip colour, not the chin."""
    from dermis.images import read_image

    mesh, _ = load_mesh(lps_paths["mesh"], "bottom-left")
    color = read_image(lps_paths["color"]).astype(float)
    h, w, _ = color.shape
    p = mesh.positions
    # the mouth: front-most points around a third of the way down the face
    front = p[:, 2] > p[:, 2].max() - 0.6
    mouth = front & (np.abs(p[:, 0]) < 0.5) & (p[:, 1] > 0.3) & (p[:, 1] < 0.9)
    forehead = front & (np.abs(p[:, 0]) < 0.6) & (p[:, 1] > 2.4)
    def redness(mask):
        uv = mesh.uvs[mask]
        texels = color[(uv[:, 1] * (h - 1)).astype(int), (uv[:, 0] * (w - 1)).astype(int)]
        return float((texels[:, 0] / (texels[:, 1] + 1)).mean())
    assert mouth.sum() > 5 and forehead.sum() > 5
    assert redness(mouth) > redness(forehead) * 1.1


@pytest.mark.parametrize("source", ["default", "lee-perry-smith"])
def test_tangents_are_orthonormal_and_follow_u(request, source):
    mesh, _ = load_mesh(_head_mesh_file(request, source), "top-left" if source == "default" else "bottom-left")
    t = mesh.tangents
    np.testing.assert_allclose(np.linalg.norm(t[:, :3], axis=1), 1.0, atol=1e-4)
    assert np.abs((t[:, :3] * mesh.normals).sum(axis=1)).max() < 1e-4
    assert set(np.unique(t[:, 3])) <= {-1.0, 1.0}


def test_tangents_on_a_plane_match_the_uv_axes():
    # a quad in the xy plane, u along +x, internal v along -y (image top is +y)
    p = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float)
    uv = np.array([[0, 1], [1, 1], [1, 0], [0, 0]], float)
    n = np.tile([0, 0, 1.0], (4, 1))
    t = compute_tangents(p, n, uv, np.array([[0, 1, 2], [0, 2, 3]]))
    np.testing.assert_allclose(t[:, :3], np.tile([1, 0, 0], (4, 1)), atol=1e-6)
    np.testing.assert_allclose(t[:, 3], 1.0)  # B = cross(N, T) = +y, toward the image top
    mirrored = compute_tangents(p, n, uv * [-1, 1], np.array([[0, 1, 2], [0, 2, 3]]))
    np.testing.assert_allclose(mirrored[:, :3], np.tile([-1, 0, 0], (4, 1)), atol=1e-6)
    np.testing.assert_allclose(mirrored[:, 3], -1.0)


OBJ_QUAD = """v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
vt 0 0
vt 1 0
vt 1 1
vt 0 1
{normals}f {faces}
"""


def test_obj_quad_without_normals(tmp_path):
    path = tmp_path / "quad.obj"
    path.write_text(OBJ_QUAD.format(normals="", faces="1/1 2/2 3/3 4/4"))
    mesh, _ = load_mesh(path)
    assert mesh.triangle_count == 2 and mesh.vertex_count == 4
    np.testing.assert_allclose(np.abs(mesh.normals[:, 2]), 1.0, atol=1e-6)
    # OBJ is bottom-left: vt (0, 0) is the image's bottom row -> internal v = 1
    corner = np.argmin(np.linalg.norm(mesh.positions, axis=1))
    np.testing.assert_allclose(mesh.uvs[corner], [0.0, 1.0], atol=1e-6)


def test_obj_with_normals_keeps_them(tmp_path):
    path = tmp_path / "quad.obj"
    path.write_text(OBJ_QUAD.format(normals="vn 0 0.6 0.8\n", faces="1/1/1 2/2/1 3/3/1 4/4/1"))
    mesh, _ = load_mesh(path)
    np.testing.assert_allclose(mesh.normals, np.tile([0, 0.6, 0.8], (4, 1)), atol=1e-6)


@pytest.mark.parametrize(
    "name, content, message",
    [
        ("nouv.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "no texture coordinates"),
        ("nan.obj", "v nan 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n", "NaN or infinite"),
        ("inf.obj", "v inf 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n", "NaN or infinite"),
        ("text.obj", "this is not a mesh at all\n", "no triangle mesh"),
        ("mesh.stl", "solid x\nendsolid x\n", "unsupported mesh format"),
    ],
)
def test_bad_meshes_raise_one_clear_error(tmp_path, name, content, message):
    path = tmp_path / name
    path.write_text(content)
    with pytest.raises(DermisError, match=message) as info:
        load_mesh(path)
    assert str(path) in str(info.value) and "\n" not in str(info.value)


def test_truncated_and_corrupt_glb(tmp_path, head_files):
    data = head_files["mesh"].read_bytes()
    truncated = tmp_path / "truncated.glb"
    truncated.write_bytes(data[: len(data) // 3])
    corrupt = tmp_path / "corrupt.glb"
    corrupt.write_bytes(b"glTF" + bytes(range(256)) * 8)
    for path in (truncated, corrupt):
        with pytest.raises(DermisError, match="cannot read|no triangle mesh|truncated|corrupt") as info:
            load_mesh(path)
        assert str(path) in str(info.value)


def test_missing_files_and_unknown_kind(tmp_path, head_files):
    with pytest.raises(DermisError, match="not found"):
        load_mesh(tmp_path / "nope.glb")
    with pytest.raises(DermisError, match="unknown map kind"):
        MapRequest.parse("colour=x.png")
    with pytest.raises(DermisError, match="does not exist"):
        load_scene(head_files["mesh"], maps=[MapRequest("color", tmp_path / "missing.png")])
    bad = tmp_path / "broken.png"
    bad.write_bytes(b"\x89PNG\r\n\x1a\n" + b"\x00" * 20)
    with pytest.raises(DermisError, match="not a readable image"):
        load_scene(head_files["mesh"], maps=[MapRequest("color", bad)])


def test_scene_file_with_relative_paths(tmp_path, head_files):
    import shutil

    shutil.copy(head_files["mesh"], tmp_path / "head.glb")
    shutil.copy(head_files["color"], tmp_path / "albedo.png")
    (tmp_path / "scene.toml").write_text(
        'mesh = "head.glb"\nuv_origin = "top-left"\nunits_per_meter = 1.25\n'
        '[maps]\ncolor = "albedo.png"\n[camera]\nview = "left"\n'
        '[[lights]]\ntype = "point"\nposition = [0, 10, 10]\nintensity = 3\n'
        "[params]\nspecular_power = 60\n[techniques]\nspecular = false\n"
    )
    scene = load_scene(tmp_path / "scene.toml")
    assert scene.units_per_meter == pytest.approx(1.25)
    assert scene.camera.view == "left" and scene.lights[0].type == "point"
    assert scene.params["specular_power"] == 60 and not scene.params.enabled("specular")
    assert scene.maps["color"].color_space == "srgb"


@pytest.mark.parametrize(
    "body, message",
    [
        ("mesh = 'head.glb'\n[params]\nspecular_pow = 3\n", "unknown parameter 'specular_pow'"),
        ("mesh = 'head.glb'\n[params]\nspecular_power = 9999\n", "out of range"),
        ("mesh = 'head.glb'\nunits_per_meter = -1\n", "positive"),
        ("mesh = 'head.glb'\n[maps]\nskin = 'a.png'\n", "unknown map kind 'skin'"),
        ("mesh = 'head.glb\n", "not a valid scene file"),
        ("mesh = 'head.glb'\nlight = 3\n", "unknown key"),
        ("mesh = 'head.glb'\n[camera]\nfov = 'wide'\n", "camera.fov: expected a number"),
        ("mesh = 'head.glb'\n[camera]\nfov = 500\n", "out of range"),
        ("mesh = 'head.glb'\n[[lights]]\ndirection = [0, 0, 1]\nintensity = 'x'\n", "intensity: expected a number"),
    ],
)
def test_bad_scene_files(tmp_path, head_files, body, message):
    import shutil

    shutil.copy(head_files["mesh"], tmp_path / "head.glb")
    (tmp_path / "scene.toml").write_text(body)
    with pytest.raises(DermisError, match=message):
        load_scene(tmp_path / "scene.toml")


def _quad_glb(path, double_sided: bool):
    import trimesh
    from PIL import Image

    quad = trimesh.Trimesh([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], [[0, 1, 2], [0, 2, 3]], process=False)
    material = trimesh.visual.material.PBRMaterial(baseColorTexture=Image.new("RGB", (4, 4)), doubleSided=double_sided)
    quad.visual = trimesh.visual.TextureVisuals(uv=[[0, 0], [1, 0], [1, 1], [0, 1]], material=material)
    quad.export(path)
    return path


def test_double_sided_comes_from_the_gltf_material_and_the_scene_file(tmp_path):
    assert load_mesh(_quad_glb(tmp_path / "two.glb", True))[0].double_sided
    assert not load_mesh(_quad_glb(tmp_path / "one.glb", False))[0].double_sided
    obj = tmp_path / "quad.obj"
    obj.write_text(OBJ_QUAD.format(normals="", faces="1/1 2/2 3/3 4/4"))
    assert not load_mesh(obj)[0].double_sided  # OBJ has no flag: single-sided, as engines draw it
    (tmp_path / "scene.toml").write_text("mesh = 'quad.obj'\ndouble_sided = true\n")
    assert load_scene(tmp_path / "scene.toml").mesh.double_sided
    (tmp_path / "bad.toml").write_text("mesh = 'quad.obj'\ndouble_sided = 'yes'\n")
    with pytest.raises(DermisError, match="double_sided: expected true or false"):
        load_scene(tmp_path / "bad.toml")


_TRIANGLE = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\n"


@pytest.mark.parametrize("text, message", [
    (_TRIANGLE + "f 1/1 2/2 9/3\n", "line 7: face corner '9/3' refers to vertex 9; the file has 3 before it"),
    (_TRIANGLE + "f 1/1 2/2 3/9\n", "line 7: face corner '3/9' refers to texture coordinate 9"),
    (_TRIANGLE + "f 1/1 2/2 -4/3\n", "refers to vertex -4"),
    ("v a b c\n" + _TRIANGLE + "f 1/1 2/2 3/3\n", "line 1: 'v a b c' is not a vertex"),
    (_TRIANGLE + "f 1/1 2/2\n", "line 7: a face needs three corners"),
    (_TRIANGLE + "f 1/a 2/2 3/3\n", "is not made of whole numbers"),
])
def test_damaged_obj_is_told_by_its_line(tmp_path, text, message):
    path = tmp_path / "damaged.obj"
    path.write_text(text)
    with pytest.raises(DermisError) as info:
        load_mesh(path)
    assert message in str(info.value) and "\n" not in str(info.value) and str(path) in str(info.value)


def test_obj_without_its_material_library_or_texture_is_read_and_told(tmp_path):
    (tmp_path / "lost.obj").write_text("mtllib gone.mtl\n" + _TRIANGLE + "usemtl skin\nf 1/1 2/2 3/3\n")
    (tmp_path / "bare.obj").write_text("mtllib m.mtl\n" + _TRIANGLE + "usemtl skin\nf 1/1 2/2 3/3\n")
    (tmp_path / "m.mtl").write_text("newmtl skin\nmap_Kd skin.png\n")
    for name, said in (("lost.obj", "material library 'gone.mtl' is not beside it"),
                       ("bare.obj", "map_Kd 'skin.png' is not beside it")):
        notices: list[str] = []
        mesh, maps = load_mesh(tmp_path / name, notices=notices)
        assert mesh.triangle_count == 1 and not maps and any(said in n for n in notices), notices
