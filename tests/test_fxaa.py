"""FXAA on a one-sample visibility buffer: its edges against a 16x supersampled render of the same head."""

from __future__ import annotations

import numpy as np
import pytest

from dermis.render.renderer import Renderer
from dermis.scene.scene import load_scene

W = H = 128


def _render(scene, ctx, size, samples, fxaa):
    params = scene.params.copy()
    params.set_technique("fxaa", fxaa)
    with Renderer(scene, size=size, samples=samples, ctx=ctx) as renderer:
        return renderer.render(params, encoding="linear")


@pytest.mark.parametrize("source", ["default", "lps"])
def test_fxaa_edges_come_closer_to_the_supersampled_render(ctx, source, request):
    # the real head's fixture skips where ../shared lacks the scan; the default head always runs
    scene = load_scene(None if source == "default" else request.getfixturevalue("lps_scene_file"))
    big = _render(scene, ctx, (4 * W, 4 * H), 0, False)
    reference = big.reshape(H, 4, W, 4, 4).mean(axis=(1, 3))  # 16 samples a pixel, box-filtered
    edges = (reference[..., 3] > 0.02) & (reference[..., 3] < 0.98)
    inside = reference[..., 3] > 0.999
    plain = _render(scene, ctx, (W, H), 0, False)
    smoothed = _render(scene, ctx, (W, H), 0, True)

    def error(image, where):
        return float(np.abs(image[..., :3] - reference[..., :3])[where].mean())

    assert edges.sum() > 100
    assert error(smoothed, edges) < 0.75 * error(plain, edges), (error(smoothed, edges), error(plain, edges))
    # inside the head FXAA also softens the skin's finest detail (pores, stubble have contrast too): the
    # error there grows, by 30 % on the default head and 52 % on the scan (45 % before the mip chains were
    # averaged exactly, render.mipmaps: both errors fell, the plain one more); bounded so a blur of everything
    # would fail
    assert error(smoothed, inside) < 1.65 * error(plain, inside)


def test_fxaa_reaches_the_pixels_just_outside_the_head(ctx):
    # drawn over the covered cells and those within a pixel of them: background pixels next to the
    # silhouette are smoothed even where they lie in a cell the head does not cover, and the
    # background further away is left exactly as it is
    from scipy.ndimage import binary_dilation

    from dermis.render.cells import CELL

    scene = load_scene(None)
    size = (160, 128)
    plain = _render(scene, ctx, size, 0, False)
    smoothed = _render(scene, ctx, size, 0, True)
    head = plain[..., 3] > 0
    ring = binary_dilation(head) & ~head
    h, w = head.shape
    # the cells as the renderer sees them (row 0 of its target is the image's bottom row)
    cells = head[::-1].reshape(h // CELL, CELL, w // CELL, CELL).any(axis=(1, 3))
    in_empty_cell = ~np.repeat(np.repeat(cells, CELL, 0), CELL, 1)[::-1]
    reached = ring & in_empty_cell & (smoothed[..., 3] > 0)
    assert reached.sum() > 0
    far = ~binary_dilation(head, iterations=2)
    np.testing.assert_array_equal(smoothed[far], plain[far])
