"""Shared fixtures: one GL context per session, the default head as files, the real head's paths, golden-image
checks."""

from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared"
LPS = SHARED / "assets" / "lee-perry-smith"
HDRI = SHARED / "assets" / "hdri" / "studio_small_09_1k.hdr"


def pytest_configure(config):
    """One cache for the run (dermis.disk_cache), empty at its start: the tables, the default head and the
    bakes are made by this run's code, and nothing is written into the user's own cache. Subprocesses
    (the command-line tests) inherit it."""
    import os
    import tempfile

    if "DERMIS_CACHE" not in os.environ:
        os.environ["DERMIS_CACHE"] = tempfile.mkdtemp(prefix="dermis-test-cache-")


def pytest_addoption(parser):
    parser.addoption("--regen-goldens", action="store_true", help="rewrite golden images from this run's renders")


@pytest.fixture(scope="session")
def ctx():
    from dermis.render.context import shared_context

    return shared_context()


@pytest.fixture(autouse=True)
def _reset_gl_state(request):
    """Tests that touch GL start from the default state (moderngl's own tests do the same)."""
    yield
    if "ctx" in request.fixturenames:
        context = request.getfixturevalue("ctx")
        context.enable_only(0)
        context.screen.use() if context.screen is not None else None
        context.gc() if hasattr(context, "gc") else None


@pytest.fixture(scope="session")
def lps_paths():
    if not (LPS / "LeePerrySmith.glb").is_file():
        pytest.skip(f"the real head scan is not at {LPS}")
    return {
        "mesh": LPS / "LeePerrySmith.glb",
        "color": LPS / "Map-COL.jpg",
        "normal": LPS / "Infinite-Level_02_Tangent_SmoothUV.jpg",
        "specular": LPS / "Map-SPEC.jpg",
        "height": LPS / "Infinite-Level_02_Disp_NoSmoothUV-4096.jpg",
    }


@pytest.fixture(scope="session")
def head_files(tmp_path_factory):
    """The embedded default head as the files a user brings: a GLB mesh (glTF's top-left UVs), a PNG per map
    and a scene file naming them with relative paths. Tests of loading and of the command line that need a
    head file but not the scan's own textures use it, so they run everywhere (the scan lives outside the
    project, in ../shared)."""
    import numpy as np
    import trimesh

    from dermis.images import write_png
    from dermis.scene.default_head import build_default_head

    folder = tmp_path_factory.mktemp("default-head")
    mesh, maps = build_default_head(texture_size=128)
    uv = np.c_[mesh.uvs[:, 0], 1.0 - mesh.uvs[:, 1]]  # trimesh keeps OBJ's bottom-left v and flips it for glTF
    glb = folder / "head.glb"
    glb.write_bytes(trimesh.Trimesh(mesh.positions, mesh.indices, vertex_normals=mesh.normals, process=False,
                                    visual=trimesh.visual.TextureVisuals(uv=uv)).export(file_type="glb"))
    paths = {"mesh": glb}
    lines = ['mesh = "head.glb"', "units_per_meter = 1.0", "[maps]"]
    for kind, image in maps.items():
        paths[kind] = folder / f"{kind}.png"
        write_png(paths[kind], image.data[..., 0] if image.data.shape[2] == 1 else image.data)
        lines.append(f'{kind} = {{ path = "{kind}.png", color_space = "{image.color_space}" }}')
    paths["scene"] = folder / "head.toml"
    paths["scene"].write_text("\n".join(lines) + "\n")
    return paths


@pytest.fixture(scope="session")
def lps_scene_file(lps_paths, tmp_path_factory):
    """A scene file for the real head, as a user would write it."""
    folder = tmp_path_factory.mktemp("lps")
    scene = folder / "lee-perry-smith.toml"
    scene.write_text(
        f'mesh = "{lps_paths["mesh"]}"\n'
        'uv_origin = "bottom-left"\n'
        "units_per_meter = 19.861\n"
        "[maps]\n"
        f'color = "{lps_paths["color"]}"\n'
        f'normal = "{lps_paths["normal"]}"\n'
        f'specular = {{ path = "{lps_paths["specular"]}", color_space = "srgb" }}\n'
    )
    return scene


@pytest.fixture
def golden(request):
    from golden import GoldenChecker

    return GoldenChecker(request.config.getoption("--regen-goldens"), request.node.name)


SMALL_HEAD_SIZE = 256  # the default head's maps place their features in metres: a small texture tests the same layout


@pytest.fixture(scope="session")
def small_head():
    """The default head built (not cached) with 256-texel maps: (mesh, maps), for the tests of how it is made."""
    from dermis.scene.default_head import build_default_head

    return build_default_head(SMALL_HEAD_SIZE)


@pytest.fixture(scope="session")
def mesh(small_head):
    return small_head[0]


@pytest.fixture(scope="session")
def maps(small_head):
    return small_head[1]
