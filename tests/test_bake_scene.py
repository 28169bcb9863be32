"""`dermis bake scene` end to end, small: maps, a scene file that renders, glowing ears. On the default head's
files (always) and on the real head (where ../shared has the scan)."""

from __future__ import annotations

import numpy as np
import pytest
from typer.testing import CliRunner

from dermis.cli import app

HEADS = {  # the fixture with the head's files, its UV origin and units
    "default": ("head_files", "top-left", "1"),
    "lee-perry-smith": ("lps_paths", "bottom-left", "19.861"),
}


@pytest.fixture(scope="module", params=list(HEADS))
def baked(request, tmp_path_factory):
    import os
    import time

    fixture, uv_origin, units = HEADS[request.param]
    paths = request.getfixturevalue(fixture)
    out = tmp_path_factory.mktemp("baked")
    previous = os.environ.get("DERMIS_CACHE")
    os.environ["DERMIS_CACHE"] = str(out / "cache")  # a cold cache of our own
    args = ["bake", "scene", str(paths["mesh"]), "--out-dir", str(out), "--uv-origin", uv_origin,
            "--units-per-meter", units, "--size", "128", "--rays", "16",
            "--map", f"color={paths['color']}", "--map", f"normal={paths['normal']}"]
    start = time.perf_counter()
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.output
    yield out, args, time.perf_counter() - start
    if previous is None:
        del os.environ["DERMIS_CACHE"]
    else:
        os.environ["DERMIS_CACHE"] = previous


def test_bake_scene_writes_every_map_and_a_scene_file(baked):
    out, args, _ = baked
    for name in ("normal", "normal-blurred", "color-saturated", "ao", "ear-mask", "nose-mask", "perspiration"):
        assert (out / f"{name}.png").is_file(), name
    text = (out / "scene.toml").read_text()
    uv_origin, units = (args[args.index(flag) + 1] for flag in ("--uv-origin", "--units-per-meter"))
    assert f'uv_origin = "{uv_origin}"' in text and f"units_per_meter = {units}" in text and "ear-mask" in text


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
