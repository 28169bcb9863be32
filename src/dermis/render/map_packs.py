"""Map packs: the grey maps and the two normal maps packed into three RGBA8 textures.

The skin shader reads 13 maps besides colour and SSS: the detail normal map and four height
taps for the bump, the blurred normal, and seven grey maps. Packed, it reads three textures
(``t_normal_pack``, ``t_surface_pack``, ``t_mask_pack``), which on a software rasteriser
is the difference between a texture fetch and ten. The packs are drawn on the GPU from the
uploaded maps (so each map's colour space is decoded by its own sampler first) and stored
as linear 8-bit data with mipmaps. The surface and mask packs are drawn once; the normal pack
depends on the normal-map and bump switches and the bump strength, and is redrawn only when
they change. Channels: see PACKS and shaders/map_packs.frag.
"""

from __future__ import annotations

import numpy as np

from .context import draw_into
from .samplers import MAP_UNITS, MASK_PACK, NORMAL_PACK, SURFACE_PACK, UNITS
from .textures import build_mipmaps

# pack sampler -> (its define in map_packs.frag, the map kind in each of r, g, b, a; None: unused)
PACKS = {
    SURFACE_PACK: ("PACK_SURFACE", ("specular", "roughness", "ao", "perspiration")),
    MASK_PACK: ("PACK_MASKS", ("ear-mask", "nose-mask", "height", "curvature")),
}
# the normal pack: rg = detail normal (normal map merged with the bump), ba = blurred normal
NORMAL_SOURCES = ("normal", "height", "normal-blurred")


def normal_pack_key(params) -> tuple:
    """What the normal pack depends on: redraw it when this changes."""
    return (params.enabled("normal-map"), params.enabled("bump"), float(params["bump_strength"]))


class MapPacks:
    """The three pack textures of one renderer; ``update`` redraws what is out of date."""

    def __init__(self, renderer):
        self.renderer = renderer
        self.ctx = renderer.ctx
        self.textures: dict = {}
        self._normal_key = None

    def _size(self, kinds) -> tuple[int, int]:
        sizes = [self.renderer._textures[k].size for k in kinds if k is not None]
        return max(s[0] for s in sizes), max(s[1] for s in sizes)

    def _draw(self, name: str, size, program, bind) -> None:
        ctx = self.ctx
        old = self.textures.get(name)
        if old is None or old.size != size:
            if old is not None:
                old.release()
            self.textures[name] = ctx.texture(size, 4)
        texture = self.textures[name]
        fbo = ctx.framebuffer(color_attachments=[texture])
        try:
            draw_into(fbo, (0, 0, *size))
            ctx.disable(ctx.DEPTH_TEST | ctx.CULL_FACE)
            bind()
            self.renderer._fullscreen(program)
        finally:
            fbo.release()
        build_mipmaps(texture)  # on llvmpipe from NumPy: GL's costs a blit shader's compilation (render.mipmaps)
        texture.anisotropy = self.renderer.anisotropy
        texture.repeat_x = texture.repeat_y = True

    def _bind_maps(self, kinds) -> None:
        for kind in kinds:
            if kind is not None:
                self.renderer._textures[kind].use(location=MAP_UNITS[kind])

    def stale(self, params) -> bool:
        """Whether a pack is missing or out of date for these parameters."""
        return any(name not in self.textures for name in PACKS) or normal_pack_key(params) != self._normal_key

    def update(self, params, map_defines: frozenset) -> bool:
        """Draw the packs that are missing or out of date; True when one was drawn."""
        r = self.renderer
        drawn = False
        for name, (define, kinds) in PACKS.items():
            if name in self.textures:
                continue
            program = r._program("fullscreen.vert", "map_packs.frag", frozenset({define}))
            self._draw(name, self._size(kinds), program, lambda kinds=kinds: self._bind_maps(kinds))
            drawn = True
        key = normal_pack_key(params)
        if key != self._normal_key:
            defines = {"PACK_NORMALS"} | (map_defines & {"HAS_NORMAL_BLURRED"})
            defines |= {d for d, on in (("TECH_NORMAL_MAP", key[0]), ("TECH_BUMP", key[1])) if on}
            program = r._program("fullscreen.vert", "map_packs.frag", frozenset(defines))
            self._draw(NORMAL_PACK, self._size(NORMAL_SOURCES), program, lambda: self._bind_maps(NORMAL_SOURCES))
            self._normal_key = key
            drawn = True
        return drawn

    def use(self) -> None:
        for name, texture in self.textures.items():
            texture.use(location=UNITS[name])

    def read(self, name: str):
        """A pack as (H, W, 4) uint8, row 0 = v 0 (tests and debugging)."""
        texture = self.textures[name]
        w, h = texture.size
        return np.frombuffer(texture.read(), np.uint8).reshape(h, w, 4)

    def release(self) -> None:
        for texture in self.textures.values():
            texture.release()
        self.textures.clear()
        self._normal_key = None
