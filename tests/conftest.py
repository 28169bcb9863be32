"""Shared fixtures: one GL context per session, the real head's paths, golden-image checks."""

from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared"
LPS = SHARED / "assets" / "lee-perry-smith"
HDRI = SHARED / "assets" / "hdri" / "studio_small_09_1k.hdr"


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
