"""The edge scene, where a profile is measured: a plate of skin half in the shadow of a blade the camera
does not see. How its response is read, that the blade shadows without being drawn (in the real-time
renderer and in the path tracer), and that the diffusion passes follow the profile across the edge."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from dermis.reference import compare as cmp
from dermis.reference import edge_scene, scenes
from dermis.render.renderer import Renderer

SIZE = (144, 96)  # half the stored reference's: 2.2 px/mm, enough for what these tests read


def _modes(*names):
    return {m.name: m for m in cmp.MODES if m.name in names}


def _render(ctx, scene, mode):
    rt = cmp.realtime_scene(scene)
    with Renderer(rt, size=SIZE, ctx=ctx, environment=cmp.black_environment(),
                  shadow_size=scenes.build("edge").shadow_size) as renderer:
        image = renderer.render(mode.params(rt.params), encoding="linear", pipeline=mode.pipeline)
        return image, renderer.camera()


def test_edge_response_reads_the_columns_across_the_plate(ctx):
    scene = scenes.build("edge").scene
    with Renderer(scene, size=SIZE, ctx=ctx) as renderer:
        camera = renderer.camera()
    xs, ys = edge_scene.plate_coordinates_mm(camera, SIZE)
    assert np.all(np.diff(xs) > 0) and np.all(np.diff(ys) < 0)  # x rightward, row 0 at the top
    assert len(xs) / (xs[-1] - xs[0]) > 2.0  # pixels per mm
    truth = 1.0 / (1.0 + np.exp(-xs / np.array([[2.0], [1.0], [0.5]])))  # (3, W): a soft step per channel
    image = np.broadcast_to(truth.T[None], (SIZE[1], SIZE[0], 3)) * 0.7
    x, response = edge_scene.edge_response(image, camera, SIZE)
    lo, hi = edge_scene.PLATEAU_MM
    plateau = truth[:, (xs >= lo) & (xs <= hi)].mean(axis=1)
    window = np.abs(xs) <= edge_scene.WINDOW_MM
    np.testing.assert_allclose(x, xs[window])
    np.testing.assert_allclose(response, (truth[:, window] / plateau[:, None]).T, rtol=1e-9)
    np.testing.assert_allclose(edge_scene.edge_error(response, response), 0.0)


def test_blade_shadows_the_plate_and_is_not_drawn(ctx):
    canonical = scenes.build("edge")
    mode = _modes("lambert+shadows")["lambert+shadows"]
    image, camera = _render(ctx, canonical.scene, mode)
    xs, ys = edge_scene.plate_coordinates_mm(camera, SIZE)
    on_plate = (np.abs(ys)[:, None] < 19) & (np.abs(xs)[None, :] < 29)
    assert (image[..., 3][on_plate] > 0.99).all()  # the plate everywhere in view: no blade drawn over it
    grey = image[..., :3].mean(-1)
    shadowed = grey[on_plate & (xs[None, :] < -1)]
    lit = grey[on_plate & (xs[None, :] > 1)]
    assert shadowed.max() < 0.02 * lit.min() and lit.min() > 0.05
    # the same plate without the blade is lit all over
    bare, _ = _render(ctx, replace(canonical.scene, occluders=()), mode)
    assert bare[..., :3].mean(-1)[on_plate & (xs[None, :] < -1)].min() > 0.5 * lit.min()


@pytest.mark.parametrize("mode", ["separable-sss", "texture-space-gaussians"])
def test_diffusion_passes_follow_the_profile_across_the_edge(ctx, mode):
    """Against the profile's own edge response (optics.edge), which is what each pass's kernel is made
    from: within 10 % energy-weighted where Lambert's sharp shadow is 18 % off in red."""
    scene = scenes.build("edge").scene
    modes = _modes(mode, "lambert+shadows")
    for name, limit in ((mode, 0.10), ("lambert+shadows", None)):
        image, camera = _render(ctx, scene, modes[name])
        x, response = edge_scene.edge_response(image, camera, SIZE)
        error = edge_scene.edge_error(response, edge_scene.theoretical_response(x, scene.skin))
        if limit is None:
            assert error[0] > 0.15, error
        else:
            assert (error < limit).all(), error
            dark = x < -2.0
            assert (response[dark, 0] > response[dark, 2]).all()  # red reaches furthest into the shadow


def test_the_path_tracer_sees_the_blade_shadow_and_not_the_blade():
    from dermis.reference.mitsuba_scene import render_reference

    scene = scenes.build("edge").scene
    result = render_reference(scene, (72, 48), spp=4, name="edge")
    grey = result.image[..., :3].mean(-1)
    assert (result.image[8:-8, 8:-8, 3] > 0.99).all()  # the plate in view, nothing over it
    assert grey[10:-10, 6:30].mean() < 0.1 * grey[10:-10, 42:66].mean()
