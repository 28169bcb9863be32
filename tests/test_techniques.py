"""Behaviour of the skin techniques on whole renders of the default head."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from dermis.params import TECHNIQUES, TECHNIQUES_BY_NAME
from dermis.render.renderer import Renderer
from dermis.scene.scene import load_scene

SIZE = (128, 128)


@pytest.fixture(scope="module")
def head_scene():
    return load_scene()


def render(scene, ctx, layer="final", preset=None, view="front", size=SIZE, **values):
    s = load_scene(preset=preset) if preset else scene
    s = replace(s, camera=replace(s.camera, view=view), params=s.params.copy())
    for name, value in values.items():
        s.params[name] = value
    with Renderer(s, size=size, ctx=ctx) as renderer:
        return renderer.render(layer=layer, encoding="linear"), renderer


def test_translucency_near_zero_front_lit_and_glowing_back_lit(head_scene, ctx):
    front, _ = render(head_scene, ctx, "translucency", preset="front")
    back, _ = render(head_scene, ctx, "translucency", preset="backlit")
    front, back = front[front[..., 3] > 0.999][:, :3], back[back[..., 3] > 0.999][:, :3]
    assert front.max() < 0.01
    assert back.max() > 0.1 and back.mean() > 20 * max(front.mean(), 1e-5)


def _projected_mask_centre(renderer, kind):
    """Pixel position of the mean vertex whose map `kind` is high (where the ears or nose are)."""
    mesh = renderer.scene.mesh
    data = renderer.scene.maps[kind].data[..., 0].astype(float) / 255.0
    h, w = data.shape
    uv = mesh.uvs
    values = data[np.clip((uv[:, 1] * h).astype(int), 0, h - 1), np.clip((uv[:, 0] * w).astype(int), 0, w - 1)]
    return values > 0.5, mesh.positions


def _to_pixel(renderer, points):
    cam = renderer.camera()
    m = cam.projection_matrix(renderer.size[0] / renderer.size[1]) @ cam.view_matrix()
    clip = np.c_[points, np.ones(len(points))] @ m.T
    ndc = clip[:, :2] / clip[:, 3:]
    return np.c_[(ndc[:, 0] * 0.5 + 0.5) * renderer.size[0], (0.5 - ndc[:, 1] * 0.5) * renderer.size[1]]


@pytest.mark.parametrize("view, kind", [("left", "ear-mask"), ("front", "nose-mask")])
def test_backlit_glow_sits_on_the_ears_and_nose(head_scene, ctx, view, kind):
    image, renderer = render(head_scene, ctx, "translucency", preset="backlit", view=view)
    glow = image[..., :3].sum(axis=2) * (image[..., 3] > 0.999)
    ys, xs = np.nonzero(glow > np.percentile(glow[glow > 0], 90))
    centre = np.array([xs.mean(), ys.mean()])
    selected, positions = _projected_mask_centre(renderer, kind)
    visible = positions[selected]
    if view == "left":
        visible = visible[visible[:, 0] > 0]  # the ear facing the camera
    target = _to_pixel(renderer, visible).mean(axis=0)
    assert np.linalg.norm(centre - target) < 0.15 * SIZE[0], (centre, target)


def test_rim_is_brighter_at_the_silhouette(head_scene, ctx):
    image, _ = render(head_scene, ctx, "rim")
    alpha = image[..., 3]
    rim = image[..., :3].sum(axis=2)
    from scipy.ndimage import binary_erosion

    inside = alpha > 0.99
    edge = inside & ~binary_erosion(inside, iterations=3)
    centre = binary_erosion(inside, iterations=20)
    assert edge.sum() > 50 and centre.sum() > 50
    assert rim[edge].mean() > 3 * rim[centre].mean()


def test_sweat_zero_gives_no_perspiration(head_scene, ctx):
    dry, _ = render(head_scene, ctx, "perspiration", sweat=0.0)
    wet, _ = render(head_scene, ctx, "perspiration", sweat=0.8)
    assert dry[dry[..., 3] > 0.999][:, :3].max() == 0.0
    assert wet[wet[..., 3] > 0.999][:, :3].max() > 0.05


@pytest.mark.parametrize("technique", [t.name for t in TECHNIQUES])
def test_every_technique_switch_changes_the_final_image(head_scene, ctx, technique):
    scene = replace(head_scene, params=head_scene.params.copy())
    through = TECHNIQUES_BY_NAME[technique].through  # a technique that changes another's input: with it on
    if through:
        scene.params.set_technique(through, True)
    scene.params["sweat"] = 0.9  # so perspiration has beads to show, even through coarse mips
    scene.params["parallax_scale"] = 0.03  # the default shift is under a texel of this 128 px head
    on = scene.params.copy()
    on.set_technique(technique, True)
    off = scene.params.copy()
    off.set_technique(technique, False)
    # the sum of Gaussians is how the texture-space pipeline blurs: switched there
    pipeline = "texture-space" if technique == "sum-of-gaussians" else "single-pass"
    with Renderer(scene, size=SIZE, ctx=ctx) as renderer:
        if technique in EXPRESSION_POSES:  # they show on a moving face only
            from dermis.animation.pose import evaluate_pose

            renderer.set_pose(evaluate_pose(scene.rig, morphs=EXPRESSION_POSES[technique]))
        a = renderer.render(on, encoding="linear", pipeline=pipeline)[..., :3]
        b = renderer.render(off, encoding="linear", pipeline=pipeline)[..., :3]
    changed = np.abs(a - b).max(axis=2) > 1e-3
    assert changed.mean() > 0.002, f"switching {technique} changed {changed.mean():.3%} of the pixels"


EXPRESSION_POSES = {"wrinkles": {"brow_raise": 1.0, "frown": 1.0}, "blood-flow": {"smile": 1.0}}


def test_the_expression_terms_leave_a_still_face_as_it_is(head_scene, ctx):
    """Wrinkles and blood flow are compiled in only while a pose folds or flushes something."""
    off = head_scene.params.copy()
    off.set_technique("wrinkles", False)
    off.set_technique("blood-flow", False)
    with Renderer(head_scene, size=SIZE, ctx=ctx) as renderer:
        np.testing.assert_array_equal(renderer.render(), renderer.render(off))


def test_ao_and_shadow_layers_are_fractions(head_scene, ctx):
    for layer in ("ao", "shadow"):
        image, _ = render(head_scene, ctx, layer)
        covered = image[..., 3] > 0.999
        values = image[covered][:, 0]
        assert 0.0 <= values.min() and values.max() <= 1.0 + 1e-3
        assert values.min() < 0.7  # some of the head is occluded / in shadow


def test_no_shadow_acne_or_peter_panning_under_a_front_light(head_scene, ctx):
    """A light from the camera sees what the camera sees: almost nothing may be in shadow."""
    image, _ = render(head_scene, ctx, "shadow", preset="front", size=(192, 192))
    covered = image[..., 3] > 0.999
    visibility = image[covered][:, 0]
    assert (visibility < 0.5).mean() < 0.02


def test_the_key_light_casts_a_nose_shadow_on_the_cheek(head_scene, ctx):
    """...and a side key does shadow: the bias does not push shadows off the head."""
    image, _ = render(head_scene, ctx, "shadow", size=(192, 192))
    covered = image[..., 3] > 0.999
    assert (image[covered][:, 0] < 0.5).mean() > 0.05
