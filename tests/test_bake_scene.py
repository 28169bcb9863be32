"""`dermis bake scene` end to end on the real head, small: maps, a scene file that renders, glowing ears."""

from __future__ import annotations

import numpy as np
import pytest
from typer.testing import CliRunner

from dermis.cli import app


@pytest.fixture(scope="module")
def baked(lps_paths, tmp_path_factory):
    import os
    import time

    out = tmp_path_factory.mktemp("baked")
    previous = os.environ.get("DERMIS_CACHE")
    os.environ["DERMIS_CACHE"] = str(out / "cache")  # a cold cache of our own
    args = ["bake", "scene", str(lps_paths["mesh"]), "--out-dir", str(out), "--uv-origin", "bottom-left",
            "--units-per-meter", "19.861", "--size", "128", "--rays", "16",
            "--map", f"color={lps_paths['color']}", "--map", f"normal={lps_paths['normal']}"]
    start = time.perf_counter()
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.output
    yield out, args, time.perf_counter() - start
    if previous is None:
        del os.environ["DERMIS_CACHE"]
    else:
        os.environ["DERMIS_CACHE"] = previous


def test_bake_scene_writes_every_map_and_a_scene_file(baked):
    out, *_ = baked
    for name in ("normal", "normal-blurred", "color-saturated", "ao", "ear-mask", "nose-mask", "perspiration"):
        assert (out / f"{name}.png").is_file(), name
    text = (out / "scene.toml").read_text()
    assert 'uv_origin = "bottom-left"' in text and "units_per_meter = 19.861" in text and "ear-mask" in text


def test_baked_scene_back_lit_from_the_side_glows_at_the_ear(baked, ctx):
    from dermis.render.renderer import Renderer
    from dermis.scene.scene import load_scene

    out, *_ = baked
    scene = load_scene(out / "scene.toml", preset="backlit", view="left")
    with Renderer(scene, size=(96, 96), ctx=ctx) as renderer:
        glow = renderer.render(layer="translucency", encoding="linear")
    lum = glow[..., :3].sum(axis=2) * (glow[..., 3] > 0.99)
    ys, xs = np.nonzero(lum > 0.5 * lum.max())
    assert lum.max() > 0.05
    # the head faces +Z, seen from +X it looks left: the ear is right of the face, above the chin
    assert 40 < xs.mean() < 80 and 15 < ys.mean() < 55, (xs.mean(), ys.mean())


def test_a_second_bake_comes_from_the_cache(baked):
    import time

    out, args, first = baked
    assert any((out / "cache").glob("ao-*.npy")) and any((out / "cache").glob("masks-*.npy"))
    start = time.perf_counter()
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0 and time.perf_counter() - start < 0.6 * first, (time.perf_counter() - start, first)
