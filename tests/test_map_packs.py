"""The map packs (render/map_packs.py) against the maps they pack, computed in NumPy."""

from __future__ import annotations

import numpy as np
import pytest

from dermis.bake.normals import decode_normals, rnm_blend
from dermis.render.map_packs import NORMAL_PACK, PACKS
from dermis.render.renderer import Renderer
from dermis.scene.camera import CameraSpec
from dermis.scene.lights import Light
from dermis.scene.maps import MapImage
from dermis.scene.scene import Scene
from test_texture_space import strip_mesh

SIZE = 64
RNG = np.random.default_rng(5)


def _grey(kind):
    return MapImage(kind, RNG.integers(0, 256, (SIZE, SIZE, 1), dtype=np.uint8), "linear", f"random {kind}")


@pytest.fixture(scope="module")
def packed(ctx):
    kinds = ("specular", "roughness", "ao", "perspiration", "ear-mask", "nose-mask", "curvature")
    maps = {kind: _grey(kind) for kind in kinds}
    smooth = np.cumsum(np.cumsum(RNG.normal(size=(SIZE, SIZE)), 0), 1)  # a rough but continuous surface
    smooth = (smooth - smooth.min()) / np.ptp(smooth)
    maps["height"] = MapImage("height", np.rint(smooth * 255).astype(np.uint8)[..., None], "linear", "height")
    normal = np.stack([RNG.uniform(0.3, 0.7, (SIZE, SIZE)), RNG.uniform(0.3, 0.7, (SIZE, SIZE)),
                       np.ones((SIZE, SIZE))], -1)
    maps["normal"] = MapImage("normal", np.rint(normal * 255).astype(np.uint8), "linear", "normal")
    maps["normal-blurred"] = MapImage("normal-blurred", np.rint(normal[::-1] * 255).astype(np.uint8), "linear", "nb")
    scene = Scene(strip_mesh(False), maps, CameraSpec(), (Light("directional", (0, 0, 1), (1, 1, 1), 1.0),))
    renderer = Renderer(scene, size=(32, 32), ctx=ctx)
    renderer.render()
    yield renderer, maps
    renderer.release()


def test_grey_packs_hold_each_map_in_its_channel(packed):
    renderer, maps = packed
    for name, (_, kinds) in PACKS.items():
        pack = renderer._packs.read(name)
        assert pack.shape == (SIZE, SIZE, 4)
        for channel, kind in enumerate(kinds):
            if kind is not None:
                np.testing.assert_array_equal(pack[..., channel], maps[kind].data[..., 0], err_msg=f"{name}.{kind}")


def _normal_xy(pack_channels):
    xy = pack_channels.astype(np.float64) / 255.0 * 2.0 - 1.0
    return np.concatenate([xy, np.sqrt(np.maximum(1.0 - (xy ** 2).sum(-1, keepdims=True), 0.0))], -1)


def test_normal_pack_is_the_normal_map_merged_with_the_bump_and_the_blurred_map(packed):
    renderer, maps = packed
    strength = float(renderer.scene.params["bump_strength"])
    pack = renderer._packs.read(NORMAL_PACK)
    h = maps["height"].data[..., 0].astype(np.float64) / 255.0
    # bump_normal_from_height: central differences one texel apart (wrapping), +Y toward the image top
    dh_du = 0.5 * (np.roll(h, -1, 1) - np.roll(h, 1, 1))
    dh_dv_up = 0.5 * (np.roll(h, 1, 0) - np.roll(h, -1, 0))
    bump = np.stack([-dh_du * strength, -dh_dv_up * strength, np.ones_like(h)], -1)
    bump /= np.linalg.norm(bump, axis=-1, keepdims=True)
    expected = rnm_blend(decode_normals(maps["normal"].data), bump)
    got = _normal_xy(pack[..., :2])
    assert np.abs(got[..., :2] - expected[..., :2]).max() < 1.5 / 127.5  # 8-bit storage
    blurred = decode_normals(maps["normal-blurred"].data)
    assert np.abs(_normal_xy(pack[..., 2:])[..., :2] - blurred[..., :2]).max() < 1.5 / 127.5


def test_normal_pack_is_redrawn_when_the_bump_changes(packed):
    renderer, maps = packed
    before = renderer._packs.read(NORMAL_PACK).copy()
    params = renderer.scene.params.copy()
    params["bump_strength"] = 0.0
    params.set_technique("normal-map", False)
    renderer.render(params)
    flat = renderer._packs.read(NORMAL_PACK)
    assert np.abs(flat[..., :2].astype(int) - 128).max() <= 1  # neither map: the flat normal
    assert np.abs(flat[..., :2].astype(int) - before[..., :2]).max() > 10
    renderer.render()
    np.testing.assert_array_equal(renderer._packs.read(NORMAL_PACK), before)
