"""Golden images of every layer, on the default head and on the real head (made on llvmpipe)."""

from __future__ import annotations

import pytest

from dermis.params import LAYERS

SCREEN_LAYERS = [layer.name for layer in LAYERS if not layer.texture_space]
from dermis.render.renderer import Renderer
from dermis.scene.scene import load_scene

SIZE = (128, 128)


@pytest.fixture(scope="module")
def default_renderer(ctx):
    scene = load_scene()
    scene.params["sweat"] = 0.9
    with Renderer(scene, size=SIZE, ctx=ctx) as renderer:
        yield renderer


@pytest.fixture(scope="module")
def lps_renderer(ctx, lps_scene_file):
    with Renderer(load_scene(lps_scene_file), size=SIZE, ctx=ctx) as renderer:
        yield renderer


@pytest.mark.parametrize("layer", SCREEN_LAYERS)
def test_default_head_layers(default_renderer, golden, layer):
    golden.check(f"default-head-{layer}", default_renderer.render(layer=layer))


@pytest.mark.parametrize("layer", SCREEN_LAYERS)
def test_real_head_layers(lps_renderer, golden, layer):
    golden.check(f"lee-perry-smith-{layer}", lps_renderer.render(layer=layer))


@pytest.mark.parametrize("preset", ["front", "backlit", "outdoor"])
def test_default_head_presets(ctx, golden, preset):
    with Renderer(load_scene(preset=preset), size=SIZE, ctx=ctx) as renderer:
        golden.check(f"default-head-preset-{preset}", renderer.render())


@pytest.mark.parametrize("layer", ["final", "texture-space-irradiance", "texture-space-blurred", "sss-mask"])
def test_default_head_texture_space(default_renderer, golden, layer):
    golden.check(f"default-head-ts-{layer}", default_renderer.render(layer=layer, pipeline="texture-space", ts_size=256))


@pytest.mark.parametrize("layer", ["final", "texture-space-blurred"])
def test_real_head_texture_space(lps_renderer, golden, layer):
    golden.check(f"lee-perry-smith-ts-{layer}", lps_renderer.render(layer=layer, pipeline="texture-space", ts_size=256))


def test_default_head_post_blur(ctx, golden):
    scene = load_scene(preset="backlit")
    scene.params.set_technique("post-blur", True)
    with Renderer(scene, size=SIZE, ctx=ctx) as renderer:
        golden.check("default-head-post-blur", renderer.render())
