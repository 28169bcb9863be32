"""Texture-space diffusion by a sum of Gaussians [d'Eon, Luebke & Enderton 2007]: the chain of blurs
against the Gaussians it stands for, on the GPU against NumPy, and across a UV seam."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.ndimage import gaussian_filter

from dermis.optics.gaussians import diffusion_stages, medium_gaussians
from dermis.optics.medium import SKIN1, SKIN2
from dermis.render.renderer import Renderer
from dermis.render.texture_space import merge_fine_stages
from dermis.scene.scene import load_scene
from test_texture_space import strip_mesh, strip_scene


@pytest.mark.parametrize("medium", [SKIN1, SKIN2])
def test_stages_chain_to_the_fitted_gaussians(medium):
    fit = medium_gaussians(medium)
    stages = diffusion_stages(fit)
    cumulative = np.cumsum([sigma ** 2 for sigma, _ in stages])  # Gaussians convolve by adding variances
    np.testing.assert_allclose(cumulative, np.sort(fit.variances_mm2), rtol=1e-9)
    weights = np.array([w for _, w in stages])
    np.testing.assert_allclose(weights.sum(0), 1.0, atol=1e-9)
    order = np.argsort(fit.variances_mm2)
    np.testing.assert_allclose(weights, fit.weights[order] / fit.weights.sum(0), atol=1e-12)
    assert fit.error < 0.1  # the fit itself: energy-weighted L2 error of r R(r) (d'Eon's objective)


def test_gaussian_chain_on_the_gpu_is_the_sum_of_gaussians(ctx):
    """An impulse through the chain (0.25 mm per texel) against NumPy's Gaussians of the fit's variances,
    weighted per channel: energy-weighted error within 6 %, energy kept, red widest."""
    from dermis.render.texture_space import TextureSpace

    size, mm = 192, 0.25
    stages = diffusion_stages(medium_gaussians(SKIN1))
    with Renderer(load_scene(), size=(16, 16), ctx=ctx) as renderer:
        ts = TextureSpace(ctx, size)
        light = np.zeros((size, size, 4), np.float32)
        light[..., 3] = 1.0
        light[size // 2, size // 2, :3] = 1000.0  # f16 targets: keep the tails above their floor
        aux = np.ones((size, size, 4), np.float32)
        aux[..., 1:3] = mm
        ts.dilated_light.write(light.astype(np.float16).tobytes())
        ts.dilated_aux.write(aux.astype(np.float16).tobytes())
        ts.find_cells(renderer, ts.dilated_light)
        ts.gaussian_pass(renderer, renderer._program("cells.vert", "ts_blur.frag", frozenset({"GAUSSIAN_CHAIN"})),
                         renderer._program("cells.vert", "ts_sum.frag"),
                         renderer._program("fullscreen.vert", "ts_downsample.frag"), stages)
        got = ts.read("blurred")
        ts.release()
    np.testing.assert_allclose(got[..., 3], 1.0, atol=2e-3)  # coverage: the stages' mean weights sum to 1
    impulse = light[..., 0]
    # the chain drops the blurs finer than a texel (merge_fine_stages): NumPy's sum takes the same
    # Gaussians; what that drop moves is the kernel's second moment, by under 1 % per channel
    merged = merge_fine_stages(stages)
    exact_moment = sum(np.array(w) * v for (_, w), v in zip(stages, np.cumsum([s ** 2 for s, _ in stages])))
    merged_moment = sum(np.array(w) * v for (_, w), v in zip(merged, np.cumsum([s ** 2 for s, _ in merged])))
    assert np.all(np.abs(merged_moment / exact_moment - 1) < 0.01), merged_moment / exact_moment
    sigma_texels = np.sqrt(np.cumsum([s ** 2 for s, _ in merged])) / mm
    expected = np.zeros((size, size, 3))
    for (_, w), s in zip(merged, sigma_texels):
        blurred = gaussian_filter(impulse, s, mode="constant", truncate=4.0) if s > 0.35 else impulse
        expected += blurred[..., None] * np.array(w)
    for c in range(3):
        error = np.abs(got[..., c] - expected[..., c]).sum() / expected[..., c].sum()
        assert error < 0.06, ("rgb"[c], error)
        assert got[..., c].sum() == pytest.approx(1000.0, rel=0.02)
    x = (np.arange(size) - size // 2) * mm
    spread = [(got[..., c].sum(0) * x ** 2).sum() / got[..., c].sum() for c in range(3)]
    assert spread[0] > spread[1] > spread[2]


def test_sum_of_gaussians_shows_no_seam(ctx):
    scene = strip_scene(strip_mesh(split_uv=True))
    params = scene.params.copy()
    params.set_technique("sum-of-gaussians", True)
    with Renderer(scene, size=(160, 80), samples=0, ctx=ctx) as renderer:
        blurred = renderer.render(params, pipeline="texture-space", ts_size=256, encoding="linear")
        reference = renderer.render(params, encoding="linear")  # single pass: no seam by construction
    steps = np.diff(blurred[40, 20:140, :3].mean(axis=1))
    expected = np.diff(reference[40, 20:140, :3].mean(axis=1))
    # a step of at most 1 % of the light where the seam is (the paper's blur: 0.45 %): the widest
    # Gaussian (sigma 4 mm, 8 texels here) reaches three times past the 8-texel dilation, and beyond
    # it each island averages its own side only
    level = reference[40, 20:140, :3].mean()
    assert np.abs(steps - expected).max() < 0.01 * level, (np.abs(steps - expected).max(), level)
