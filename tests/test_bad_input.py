"""Regression tests for every class of bad input found by fuzzing (docs/reliability.md): each ends in one
DermisError line naming the file, key or value, never another exception, a hang or a garbage image."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import zlib
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from dermis.cli import app
from dermis.errors import DermisError
from dermis.scene.loaders import load_mesh
from dermis.scene.scene import load_scene

OBJ_QUAD = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nf 1/1 2/2 3/3 4/4\n"


def user_error(fn, *args, match: str | None = None, **kwargs) -> str:
    """Call ``fn``; it must raise DermisError with a one-line message (containing ``match``)."""
    with pytest.raises(DermisError) as info:
        fn(*args, **kwargs)
    message = str(info.value)
    assert "\n" not in message and len(message) < 700, message
    if match is not None:
        assert match in message, message
    return message


def cli_error(*args, match: str | None = None) -> str:
    result = CliRunner().invoke(app, [str(a) for a in args])
    assert result.exit_code == 2, (result.exit_code, result.output, result.exception)
    assert result.exception is None or isinstance(result.exception, SystemExit), result.exception
    text = " ".join(result.output.split())
    assert "Traceback" not in text and text.startswith("error:"), text
    if match is not None:
        assert match in text, text
    return text


# --- scene files ----------------------------------------------------------------------------------

def _scene(tmp_path: Path, body: str | bytes, name: str = "scene.toml") -> Path:
    path = tmp_path / name
    (path.write_bytes if isinstance(body, bytes) else path.write_text)(body)
    (tmp_path / "quad.obj").write_text(OBJ_QUAD)
    return path


@pytest.mark.parametrize("body, match", [
    (b"mesh = 'quad.obj'\n# caf\xe9\n", "line 2 is not UTF-8"),
    ("x = " + "[" * 5000 + "]" * 5000 + "\n", "not a valid scene file"),
    ("units_per_meter = " + "9" * 5000 + "\n", "not a valid scene file"),
    ("units_per_meter = 1" + "0" * 400 + "\n", "too large"),
    ("lights = [1]\n", "expected a table"),
    ("lights = 5\n", "[[lights]]"),
    ("camera = 'front'\n", "camera: expected a table"),
    ("[camera]\nview = []\n", "camera.view: expected text"),
    ("params = 'x'\n", "params: expected a table"),
    ("techniques = 5\n", "techniques: expected a table"),
    ("[techniques]\nrim = 1\n", "expected true or false"),
    ("maps = 'x'\n", "maps: expected a table"),
    ("[maps]\ncolor = [1, 2]\n", "maps.color: expected a table"),
    ("[maps]\ncolor = 3\n", "maps.color: expected a table"),
    ("[maps]\ncolor = { path = 5 }\n", "expected a file path"),
    ("mesh = 5\n", "mesh: expected a file path"),
    ("[params]\nbackground = 'abc'\n", "needs a number"),
    ("[params]\nbackground = [1, [2], 3]\n", "needs a number"),
    ("[params]\nspecular_power = true\n", "needs a number"),
    ("[camera]\nposition = [0, 0, 1e400]\n", "out of range"),
    ("[camera]\nposition = [1, 2, 3]\ntarget = [1, 2, 3]\n", "same point"),
    ("[[lights]]\ndirection = [1e308, 0, 0]\n", "out of range"),
    ("[[lights]]\ndirection = [0, 0, 0]\n", "non-zero direction"),
    ("[[lights]]\ndirection = [0, 0, 1]\nbrightness = 2\n", "unknown key"),
    ("[[lights]]\ndirection = [0,0,1]\n" * 5, "at most 4"),
    ("[params]\nspecular_power = " + "[" * 40 + "]" * 40 + "\n", "needs a number"),
    ("[[lights]]\ndirection = " + "[" * 1000 + "]" * 1000 + "\n", "nested more than 64 deep"),  # tomllib's own
    # recursion near the limit once printed "Exception ignored in sys.unraisablehook" on its own
    ("# " + "[" * 100 + "\n[params]\nspecular_power = '" + "[" * 100 + "'\n", "needs a number"),  # in comments
    # and strings, brackets are no nesting
])
def test_bad_scene_file_values(tmp_path, body, match):
    user_error(load_scene, _scene(tmp_path, body), match=match)


def test_scene_path_component_too_long(tmp_path):
    user_error(load_scene, _scene(tmp_path, f"mesh = '{'a' * 300}.obj'\n"), match="longer than 255")
    user_error(load_scene, tmp_path / ("b" * 300 + ".toml"), match="longer than 255")


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no FIFOs here")
def test_scene_file_that_is_a_fifo_does_not_hang(tmp_path):
    fifo = tmp_path / "scene.toml"
    os.mkfifo(fifo)
    user_error(load_scene, fifo, match="not a regular file")


@pytest.mark.parametrize("device", ["/dev/zero", "/dev/urandom"])
def test_scene_file_linked_to_a_device_is_not_read(tmp_path, device):
    if not Path(device).exists():
        pytest.skip(f"{device} absent")
    link = tmp_path / "scene.toml"
    link.symlink_to(device)
    user_error(load_scene, link, match="not a regular file")


def test_oversized_scene_file(tmp_path):
    user_error(load_scene, _scene(tmp_path, "# " + "x" * (2 << 20) + "\n"), match="larger than")


# --- confine ----------------------------------------------------------------------------------------

def test_confine_refuses_files_outside_the_folder(tmp_path):
    inside = tmp_path / "inside"
    inside.mkdir()
    (tmp_path / "quad.obj").write_text(OBJ_QUAD)
    (inside / "quad.obj").write_text(OBJ_QUAD)
    (inside / "ok.toml").write_text("mesh = 'quad.obj'\nunits_per_meter = 1\n")
    assert load_scene(inside / "ok.toml", confine=inside).mesh.triangle_count == 2
    (inside / "up.toml").write_text("mesh = '../quad.obj'\n")
    user_error(load_scene, inside / "up.toml", confine=inside, match="outside the confining folder")
    (inside / "abs.toml").write_text(f"mesh = 'quad.obj'\n[maps]\ncolor = '{tmp_path / 'x.png'}'\n")
    user_error(load_scene, inside / "abs.toml", confine=inside, match="outside the confining folder")
    (inside / "link.obj").symlink_to(tmp_path / "quad.obj")
    (inside / "link.toml").write_text("mesh = 'link.obj'\n")
    user_error(load_scene, inside / "link.toml", confine=inside, match="outside the confining folder")
    # without --confine, local use is as before
    assert load_scene(inside / "up.toml").mesh.triangle_count == 2


def test_confine_covers_the_files_a_gltf_names(tmp_path):
    inside = tmp_path / "inside"
    inside.mkdir()
    (tmp_path / "secret.bin").write_bytes(b"\0" * 64)
    (inside / "head.gltf").write_text(json.dumps({"asset": {"version": "2.0"}, "buffers": [{"uri": "../secret.bin", "byteLength": 64}]}))
    (inside / "scene.toml").write_text("mesh = 'head.gltf'\n")
    user_error(load_scene, inside / "scene.toml", confine=inside, match="outside the confining folder")
    cli_error("render", inside / "scene.toml", "--confine", inside, "--out", tmp_path / "x.png", match="outside")
    assert not (tmp_path / "x.png").exists()


# --- meshes -----------------------------------------------------------------------------------------

def _quad_gltf(tmp_path: Path, texture: bytes | None = None, **node) -> Path:
    """A textured quad as .gltf + .bin (written by trimesh), then its node and image patched."""
    import trimesh
    from PIL import Image

    quad = trimesh.Trimesh([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], [[0, 1, 2], [0, 2, 3]], process=False)
    material = trimesh.visual.material.PBRMaterial(baseColorTexture=Image.new("RGB", (4, 4), (200, 100, 50)))
    quad.visual = trimesh.visual.TextureVisuals(uv=[[0, 0], [1, 0], [1, 1], [0, 1]], material=material)
    path = tmp_path / "quad.gltf"
    files = quad.export(file_type="gltf")
    for name, data in files.items():
        (tmp_path / name).write_bytes(data)
    gltf = json.loads((tmp_path / "model.gltf").read_text())
    gltf["nodes"][0].update(node)
    if texture is not None:
        (tmp_path / "texture.png").write_bytes(texture)
        gltf["images"] = [{"uri": "texture.png"}]
    path.write_text(json.dumps(gltf))
    return path


def test_damaged_texture_beside_a_gltf(tmp_path):
    from PIL import Image
    import io

    buffer = io.BytesIO()
    Image.new("RGB", (64, 64), (10, 20, 30)).save(buffer, "PNG")
    png = buffer.getvalue()
    user_error(load_mesh, _quad_gltf(tmp_path, texture=png[: len(png) // 2]), match="quad.gltf")


def test_gltf_base_color_texture_that_is_a_number(tmp_path):
    path = _quad_gltf(tmp_path)
    gltf = json.loads(path.read_text())
    gltf["materials"][0].setdefault("pbrMetallicRoughness", {})["baseColorTexture"] = 2
    path.write_text(json.dumps(gltf))
    try:
        mesh, maps = load_mesh(path)
    except DermisError as exc:
        assert "\n" not in str(exc)
    else:
        assert "color" not in maps


@pytest.mark.parametrize("node, match", [
    ({"scale": [0, 0, 0]}, "scale of 0"),
    ({"scale": [1, 0, 1]}, "scale of 0"),
    ({"matrix": [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0]}, None),
])
def test_gltf_degenerate_node_transforms(tmp_path, node, match):
    user_error(load_mesh, _quad_gltf(tmp_path, **node), match=match)


@pytest.mark.parametrize("obj, match", [
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0\nvt 1\nvt 0.5\nf 1/1 2/2 3/3\n", "two numbers"),
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 0/1 2/2 3/3\n", "face index 0"),
    ("v 1e300 0 0\nv 0 1 0\nv 0 0 1\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n", "from the origin"),
    ("v 1e38 0 0\nv 0 1 0\nv 0 0 1\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n", "from the origin"),
    ("v 1 1 1\nv 1 1 1\nv 1 1 1\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n", "zero area"),
    ("v 0 0 0\nv 1 1 1\nv 2 2 2\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n", "zero area"),
])
def test_bad_obj_geometry(tmp_path, obj, match):
    path = tmp_path / "bad.obj"
    path.write_text(obj)
    user_error(load_mesh, path, match=match)


def test_mesh_path_that_is_a_folder(tmp_path):
    folder = tmp_path / "head.glb"
    folder.mkdir()
    user_error(load_mesh, folder, match="is a folder")


# --- images -----------------------------------------------------------------------------------------

def _png_chunk(kind: bytes, payload: bytes) -> bytes:
    return len(payload).to_bytes(4, "big") + kind + payload + zlib.crc32(kind + payload).to_bytes(4, "big")


def test_image_claiming_a_huge_size_is_refused_before_decoding(tmp_path):
    from dermis.scene.maps import load_map

    ihdr = (30000).to_bytes(4, "big") * 2 + bytes([8, 2, 0, 0, 0])
    png = b"\x89PNG\r\n\x1a\n" + _png_chunk(b"IHDR", ihdr) + _png_chunk(b"IDAT", zlib.compress(b"\0" * 100)) + _png_chunk(b"IEND", b"")
    (tmp_path / "bomb.png").write_bytes(png)
    user_error(load_map, "color", tmp_path / "bomb.png", match="claims 30000x30000")


def test_truncated_dds_and_reordered_palette_png(tmp_path):
    from PIL import Image

    from dermis.scene.maps import load_map

    Image.new("RGB", (16, 16), (1, 2, 3)).save(tmp_path / "a.dds")
    data = (tmp_path / "a.dds").read_bytes()
    (tmp_path / "cut.dds").write_bytes(data[: len(data) // 3])
    user_error(load_map, "color", tmp_path / "cut.dds", match="cut.dds")
    Image.new("P", (8, 8)).save(tmp_path / "p.png")
    raw = (tmp_path / "p.png").read_bytes()
    chunks, i = [], 8
    while i < len(raw):
        n = int.from_bytes(raw[i:i + 4], "big")
        chunks.append(raw[i:i + 12 + n])
        i += 12 + n
    kinds = [c[4:8] for c in chunks]
    plte, idat = kinds.index(b"PLTE"), kinds.index(b"IDAT")
    chunks[plte], chunks[idat] = chunks[idat], chunks[plte]
    (tmp_path / "order.png").write_bytes(raw[:8] + b"".join(chunks))
    try:
        load_map("color", tmp_path / "order.png")
    except DermisError as exc:
        assert "order.png" in str(exc) and "\n" not in str(exc)


def test_map_wider_than_the_gl_allows(ctx):
    from dermis.render.textures import upload_map
    from dermis.scene.maps import MapImage

    limit = int(ctx.info["GL_MAX_TEXTURE_SIZE"])
    wide = MapImage("roughness", np.zeros((1, limit + 1, 1), np.uint8), "linear", "wide.png")
    user_error(upload_map, ctx, wide, match="larger than this OpenGL's largest texture")


def test_native_decoders_write_nothing_but_the_one_line(tmp_path):
    """libjpeg prints 'Premature end of JPEG file' on its own; the user sees dermis' line only."""
    from PIL import Image

    Image.new("RGB", (256, 256), (120, 80, 60)).save(tmp_path / "c.jpg", quality=90)
    data = (tmp_path / "c.jpg").read_bytes()
    (tmp_path / "cut.jpg").write_bytes(data[: len(data) // 2])
    Image.new("RGB", (64, 64)).save(tmp_path / "t.tif")
    (tmp_path / "cut.tif").write_bytes((tmp_path / "t.tif").read_bytes()[:300])
    for bad in ("cut.jpg", "cut.tif"):
        result = subprocess.run([sys.executable, "-m", "dermis", "render", "--size", "32x24", "--map", f"color={tmp_path / bad}",
                                 "--out", str(tmp_path / "o.png")], capture_output=True, text=True, timeout=120)
        lines = [line for line in result.stderr.splitlines() if line.strip()]
        assert result.returncode == 2 and len(lines) == 1 and lines[0].startswith("error:"), result.stderr
        assert bad in lines[0]
    assert not (tmp_path / "o.png").exists()


# --- environments -----------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def baked_environment(tmp_path_factory):
    from dermis.bake.environment import default_environment, save_environment

    folder = tmp_path_factory.mktemp("env") / "env"
    save_environment(default_environment(16), folder)
    return folder


_ZERO_ROWS = [[0.0, 0.0, 0.0]] * 8


@pytest.mark.parametrize("key, value", [
    ("irradiance_size", float("inf")),
    ("irradiance_size", 1e308),
    ("irradiance_size", 32.5),
    ("irradiance_size", 10**30),
    ("sh9", None),
    ("sh9", [[float("nan"), 0.0, 0.0]] + _ZERO_ROWS),
    ("sh9", [[1e308, 0.0, 0.0]] + _ZERO_ROWS),
    ("sh9", [["1", 0.0, 0.0]] + _ZERO_ROWS),
    ("radiance_sizes", [float("inf")]),
    ("radiance_sizes", "16"),
])
def test_bad_environment_descriptions(tmp_path, baked_environment, key, value):
    import shutil

    from dermis.bake.environment import load_environment

    folder = tmp_path / "env"
    shutil.copytree(baked_environment, folder)
    meta = json.loads((folder / "environment.json").read_text())
    meta[key] = value
    (folder / "environment.json").write_text(json.dumps(meta))  # NaN and Infinity as Python's json writes them
    user_error(load_environment, folder, match=key)


# --- outputs and cameras ------------------------------------------------------------------------------

def test_outputs_that_cannot_be_written(tmp_path):
    (tmp_path / "file").write_text("x")
    cli_error("render", "--size", "16x16", "--out", tmp_path / "file" / "x.png", match="is a file")
    cli_error("render", "--size", "16x16", "--out", tmp_path / ("n" * 300 + ".png"), match="longer than")
    cli_error("bake", "perspiration", "--out", tmp_path / "file" / "p.png", match="is a file")
    cli_error("bake", "environment", "--out-dir", tmp_path / "file", match="not a folder")


def test_api_cameras_and_lights_that_cannot_render():
    from dermis.scene.camera import CameraSpec
    from dermis.scene.lights import Light

    user_error(CameraSpec, position=(0.0, 0.0, 1.0), target=(0.0, 0.0, 1.0), match="same point")
    user_error(CameraSpec, position=(float("inf"), 0.0, 1.0), match="finite")
    user_error(CameraSpec, fov_y=float("nan"), match="fov")
    user_error(Light, "directional", (1e308, 0.0, 0.0), match="within")


def test_camera_placed_on_the_head_centre(tmp_path):
    from dermis.scene.camera import CameraSpec, frame_box

    user_error(frame_box, CameraSpec(position=(0.0, 0.0, 0.0)), np.array([-1.0] * 3), np.array([1.0] * 3), 1.0,
               match="sits on its target")


# --- units --------------------------------------------------------------------------------------------

@pytest.mark.parametrize("source, units", [("default", 1.0), ("lee-perry-smith", 19.861)])
def test_units_are_estimated_and_announced(request, source, units):
    """A mesh file without units gets them estimated from the head's size, with a notice; given units are kept.
    The default head's file (modelled in metres) always; the scan (1 unit = 5.035 cm) where ../shared has it."""
    mesh = request.getfixturevalue("head_files" if source == "default" else "lps_paths")["mesh"]
    uv_origin = None if source == "default" else "bottom-left"
    scene = load_scene(mesh, uv_origin=uv_origin)
    assert scene.units_per_meter == pytest.approx(units, rel=0.15)
    assert any("estimated from the head's size" in n and "--units-per-meter" in n for n in scene.notices)
    given = load_scene(mesh, uv_origin=uv_origin, units_per_meter=units)
    assert given.units_per_meter == units and not any("estimated" in n for n in given.notices)


@pytest.mark.parametrize("scale", [0.001, 1.0, 100.0])
def test_units_estimate_follows_the_scale(scale):
    from dermis.scene.default_head import build_default_head
    from dermis.scene.units import estimate_units_per_meter

    mesh, _ = build_default_head(texture_size=16)
    units = estimate_units_per_meter(mesh.positions * scale)
    assert units == pytest.approx(estimate_units_per_meter(mesh.positions) * scale, rel=1e-6)
    assert units == pytest.approx(scale, rel=0.1)  # modelled in metres


def test_units_estimate_of_the_default_head():
    from dermis.scene.default_head import build_default_head
    from dermis.scene.units import estimate_units_per_meter

    mesh, _ = build_default_head()
    assert estimate_units_per_meter(mesh.positions) == pytest.approx(1.0, rel=0.1)  # modelled in metres


def test_empty_masks_are_not_written(tmp_path, head_files):
    out = tmp_path / "masks"
    cli_error("bake", "masks", head_files["mesh"], "--out-dir", out, "--size", "64", "--rays", "4",
              "--units-per-meter", "0.02", match="both masks came out empty")
    assert not (out / "ear-mask.png").exists() and not (out / "nose-mask.png").exists()


# --- shaders ------------------------------------------------------------------------------------------

def test_missing_or_broken_shader_is_one_line(tmp_path, monkeypatch):
    import shutil

    from dermis.render import shader_source

    folder = tmp_path / "shaders"
    shutil.copytree(shader_source.shader_dir(), folder)
    (folder / "ts_cull.geom").unlink()
    (folder / "floor.frag").write_text("void main() { this is not glsl; }\n")
    monkeypatch.setattr(shader_source, "_shader_dir_override", str(folder))
    shader_source.clear_cache()
    try:
        cli_error("render", "--size", "16x16", "--pipeline", "texture-space", "--out", tmp_path / "ts.png",
                  match="ts_cull.geom is missing")
        from dermis.errors import ShaderError
        from dermis.render.renderer import Renderer

        with Renderer(load_scene(None), size=(16, 16), samples=0) as renderer:
            renderer.floor = True
            with pytest.raises(ShaderError) as info:
                renderer.render()
        assert "GLSL compile failed" in str(info.value) and "\n" not in str(info.value) and info.value.log
    finally:
        monkeypatch.setattr(shader_source, "_shader_dir_override", None)
        shader_source.clear_cache()
    assert not (tmp_path / "ts.png").exists()


# --- what the fuzz suite found (tests/fuzzing.py) ------------------------------------------------------

def _tiny_glb(tmp_path: Path, patch=None, material: bool = True) -> Path:
    import random

    from fuzzing import build_gltf, glb_bytes, tiny_mesh

    mesh = tiny_mesh(random.Random(3))
    if patch is not None:
        patch(mesh)
    g = build_gltf(mesh)
    if not material:
        del g.doc["materials"], g.doc["meshes"][0]["primitives"][0]["material"]
    path = tmp_path / "tiny.glb"
    path.write_bytes(glb_bytes(g.doc, g.blob))
    return path


def _render_small(scene):
    from dermis.render.renderer import Renderer

    with Renderer(scene, size=(48, 32), samples=0) as renderer:
        return renderer.render(encoding="linear")


@pytest.mark.parametrize("bad", [0.0, float("nan"), float("inf")])
def test_zero_or_nan_file_normals_are_replaced(tmp_path, bad):
    def spoil(mesh):
        mesh.normals[::3] = bad

    scene = load_scene(_tiny_glb(tmp_path, spoil), units_per_meter=1.0)
    assert np.isfinite(scene.mesh.normals).all()
    assert np.allclose(np.linalg.norm(scene.mesh.normals, axis=1), 1.0, atol=1e-5)
    assert np.isfinite(_render_small(scene)).all()


def test_zero_area_triangles_are_left_out_with_a_notice(tmp_path):
    def collapse(mesh):
        mesh.indices[:3] = mesh.indices[:3, :1]  # three triangles with one corner thrice

    notices: list[str] = []
    mesh, _ = load_mesh(_tiny_glb(tmp_path, collapse), notices=notices)
    assert any("have no area and are left out" in n for n in notices), notices
    scene = load_scene(_tiny_glb(tmp_path, collapse), units_per_meter=1.0)
    assert np.isfinite(_render_small(scene)).all()


def test_absurd_uvs_are_refused(tmp_path):
    def stretch(mesh):
        mesh.uvs[0] = 3e38

    user_error(load_mesh, _tiny_glb(tmp_path, stretch), match="texture coordinate")


def test_gltf_with_uvs_and_no_material_keeps_its_uvs(tmp_path):
    mesh, _ = load_mesh(_tiny_glb(tmp_path, material=False))
    assert mesh.uvs.std() > 0.1  # not refused as "no texture coordinates"


def test_glb_whose_json_is_not_utf8(tmp_path):
    path = _tiny_glb(tmp_path)
    data = bytearray(path.read_bytes())
    data[30] = 0xFF
    path.write_bytes(bytes(data))
    user_error(load_mesh, path, match="not UTF-8")


def test_environment_brighter_than_any_capture(tmp_path):
    from dermis.images import write_exr
    from dermis.bake.environment import load_environment

    panorama = np.full((16, 32, 3), 0.5, np.float32)
    panorama[3, 5] = 1.6e38
    write_exr(tmp_path / "env.exr", panorama, half=False)
    user_error(load_environment, tmp_path / "env.exr", match="radiance")


def test_damaged_exr_prints_nothing_of_its_own(tmp_path):
    from dermis.images import write_exr

    write_exr(tmp_path / "a.exr", np.random.default_rng(0).random((64, 64, 3)).astype(np.float32), half=False)
    data = (tmp_path / "a.exr").read_bytes()
    (tmp_path / "cut.exr").write_bytes(data[: len(data) // 2])
    result = subprocess.run([sys.executable, "-c", "import dermis.images as i\ntry: i.read_exr('cut.exr')\n"
                             "except Exception as e: print('REJECTED', type(e).__name__)"],
                            cwd=tmp_path, capture_output=True, text=True, timeout=60)
    assert result.stdout.strip() == "REJECTED DermisError" and result.stderr == "", (result.stdout, result.stderr)


def test_bake_ranges_are_usage_errors(tmp_path):
    cli_error("bake", "thickness", tmp_path / "x.glb", "--out", tmp_path / "t.png", "--rays", "-5", match="--rays")
    cli_error("bake", "ao", tmp_path / "x.glb", "--out", tmp_path / "t.png", "--size", "5", match="--size")


def test_a_frame_that_shows_nothing_is_not_written(tmp_path):
    from dermis.output import write_image

    frame = np.zeros((8, 8, 4), np.float32)
    user_error(write_image, tmp_path / "empty.exr", frame, match="shows nothing")
    frame[2, 2] = (0.5, 0.5, 0.5, 1.0)
    frame[3, 3, 0] = np.nan
    user_error(write_image, tmp_path / "nan.exr", frame, match="NaN")
    assert not list(tmp_path.iterdir())
    (tmp_path / "scene.toml").write_text("[camera]\nposition = [0, 0, -0.05]\ntarget = [0, 0, -0.06]\n")
    cli_error("render", tmp_path / "scene.toml", "--size", "32x24", "--out", tmp_path / "inside.png",
              match="shows nothing")
    assert not (tmp_path / "inside.png").exists()


def test_bake_seed_and_tiny_height_map(tmp_path):
    from PIL import Image

    cli_error("bake", "perspiration", "--out", tmp_path / "p.png", "--seed", "-1", match="--seed")
    Image.new("L", (1, 40)).save(tmp_path / "thin.png")
    cli_error("bake", "normal-from-height", tmp_path / "thin.png", "--out", tmp_path / "n.png", match="2x2")
    assert not (tmp_path / "n.png").exists()


def test_grey_and_alpha_colour_map_is_grey(tmp_path, ctx):
    """A colour map saved as grey + alpha (PNG mode LA) is grey skin, not red and green channels."""
    from PIL import Image

    from dermis.optics.skin_albedo import pigment_scale
    from dermis.scene.maps import load_map

    Image.new("LA", (16, 16), (128, 255)).save(tmp_path / "la.png")
    image = load_map("color", tmp_path / "la.png")
    assert image.data.shape == (16, 16, 3) and (image.data == 128).all()
    assert np.allclose(pigment_scale(image), pigment_scale(image)[0])


def test_baked_environment_cube_with_absurd_radiance(tmp_path, baked_environment):
    import shutil

    from dermis.bake.environment import load_environment
    from dermis.images import read_exr, write_exr

    folder = tmp_path / "env"
    shutil.copytree(baked_environment, folder)
    cube = read_exr(folder / "irradiance.exr")
    cube[0, 0, 0] = 1e30
    write_exr(folder / "irradiance.exr", cube[..., :3], half=False)
    user_error(load_environment, folder, match="radiance past")
