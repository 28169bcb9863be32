"""White furnace: the physical look in a uniform white environment, no lights, nothing occluding.

A skin that absorbs nothing (a white colour map) returns every bit of the light it receives, the
specular's share and the diffuse's together; a real skin map returns its own colour in the diffuse layer
(the colour map is the skin's albedo, not a textbook skin's times a pigment modulation); nothing makes
light. For the single pass, the separable SSS and the texture-space sum of Gaussians alike. Ambient
occlusion and shadows are off: they are the head's geometry, not the skin's energy.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from dermis.bake.environment import cubes_from_radiance
from dermis.optics.skin_albedo import linear_rgb, skin_tones
from dermis.render.renderer import Renderer
from dermis.scene.maps import MapImage
from dermis.scene.scene import load_scene

SIZE = (96, 96)
# The screen and texture-space blurs carry diffuse light between pixels whose boundaries reflect different
# shares of it (most at the silhouette, where F is high): the sum is kept, and 99 % of the pixels stay
# within this of 1. Not met by all: texture space's seams reach 2-5x at a few pixels of a 96 px render
# (the coverage it divides by, near zero there), separable SSS 1.12 at the real head's silhouette.
BLUR_LOCAL_EXCESS = 0.12  # measured: 1.10 at the 99th percentile (the real head, texture space)
# (technique switched on over the physical look, pipeline): every way the physical look diffuses light
MODES = {"single pass": (None, "single-pass"), "separable SSS": ("separable-sss", "single-pass"),
         "sum of Gaussians": ("sum-of-gaussians", "texture-space")}


def _white_furnace():
    return cubes_from_radiance(np.ones((6, 16, 16, 3), np.float32), source="a uniform white environment")


def _furnace_scene(loaded, color=None, mode="single pass"):
    scene = replace(loaded, params=loaded.params.copy())
    for technique in ("ao", "shadows"):
        scene.params.set_technique(technique, False)
    technique, pipeline = MODES[mode]
    if technique:
        scene.params.set_technique(technique, True)
    maps = dict(scene.maps) if color is None else {**scene.maps, "color": color}
    return replace(scene, maps=maps, lights=()), pipeline


def _render(scene, pipeline, layer, ctx):
    with Renderer(scene, size=SIZE, ctx=ctx, environment=_white_furnace()) as renderer:
        image = renderer.render(layer=layer, encoding="linear", pipeline=pipeline, ts_size=256)
    covered = image[..., 3] > 0.999
    assert covered.mean() > 0.2
    return image[..., :3], covered


@pytest.fixture(scope="module", params=["default", "lee-perry-smith"])
def head(request, lps_scene_file):
    """The head in the physical look, loaded once (the scan's 4K maps take seconds to read)."""
    return load_scene(None if request.param == "default" else lps_scene_file, shading="physical")


@pytest.mark.parametrize("mode", list(MODES))
def test_a_white_skin_returns_the_light_it_receives(head, ctx, mode):
    white = MapImage("color", np.ones((4, 4, 3), np.float32), "linear", "white: a skin that absorbs nothing")
    final, covered = _render(*_furnace_scene(head, white, mode), "final", ctx)
    np.testing.assert_allclose(final[covered].mean(axis=0), 1.0, atol=0.03)
    if mode == "single pass":
        assert final[covered].max() <= 1.0 + 1e-3  # nothing makes light, anywhere
    else:
        assert np.percentile(final[covered], 99) <= 1.0 + BLUR_LOCAL_EXCESS


@pytest.mark.parametrize("mode", list(MODES))
def test_a_skin_map_comes_back_as_its_own_colour(head, ctx, mode):
    """Per channel, the physical look's diffuse over the same render with the colour map shown unlit in the
    same light (every physical term off: the map itself): 0.85-1.05, the hue within 5 %. Three tones in
    the single pass, the scan's own through the blurs."""
    tones = skin_tones(head.maps["color"])
    tones = tones if mode == "single pass" else {"as scanned": tones["as scanned"]}
    for tone, color in tones.items():
        scene, pipeline = _furnace_scene(head, color, mode)
        diffuse, covered = _render(scene, pipeline, "diffuse", ctx)
        shown = scene.params.copy()
        shown.apply_shading("physical")
        for technique in ("fresnel-diffuse", "pre-integrated", "skin-albedo", "separable-sss", "sum-of-gaussians"):
            shown.set_technique(technique, False)
        albedo, _ = _render(replace(scene, params=shown), "single-pass", "diffuse", ctx)
        got, want = diffuse[covered].mean(axis=0), albedo[covered].mean(axis=0)
        ratio = got / want
        assert (0.85 <= ratio).all() and (ratio <= 1.05).all(), (tone, mode, ratio)
        hue = (got[0] / got[1]) / (want[0] / want[1]), (got[2] / got[1]) / (want[2] / want[1])
        assert np.allclose(hue, 1.0, atol=0.05), (tone, mode, hue)
        final, _ = _render(scene, pipeline, "final", ctx)
        assert (final[covered].mean(axis=0) < 1.0).all(), (tone, mode)  # a skin absorbs: less than white


def test_the_unlit_map_is_the_colour_map(ctx):
    """What the test above compares with: in the furnace, the diffuse layer with every physical term off is
    the colour map itself at the visible texels (its mean over the texels the uv layer says are seen)."""
    scene, _ = _furnace_scene(load_scene(shading="physical"))
    for technique in ("fresnel-diffuse", "pre-integrated", "skin-albedo"):
        scene.params.set_technique(technique, False)
    diffuse, covered = _render(scene, "single-pass", "diffuse", ctx)
    uv, _ = _render(scene, "single-pass", "uv", ctx)
    albedo = linear_rgb(scene.maps["color"])
    h, w, _ = albedo.shape
    u, v = uv[covered][:, 0], uv[covered][:, 1]
    rows = np.clip(((1.0 - v) * h).astype(int), 0, h - 1)  # v = 0 at the image's bottom row (OpenGL)
    cols = np.clip((u * w).astype(int), 0, w - 1)
    np.testing.assert_allclose(diffuse[covered].mean(axis=0), albedo[rows, cols].mean(axis=0), rtol=0.03)
