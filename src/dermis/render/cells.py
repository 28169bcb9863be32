"""Drawing a pass only over the cells of a target that hold coverage (shaders/cells.*).

On a software rasteriser a full-screen pass runs its whole fragment shader on every 4x4 block,
covered or not, whatever its branches say. The visibility buffer's shading and the texture-space
dilation and blur matter only where the mesh is, so they are drawn as quads over the covered
16-texel cells: a mask pass finds them, and a quad per cell collapses to nothing where there is
no coverage (no read-back, no CPU in the loop).
"""

from __future__ import annotations

import numpy as np

from .context import draw_into
from .shader_source import set_uniform
from .samplers import UNITS

CELL = 16  # texels a side: 4x4 of llvmpipe's blocks


class CoverageCells:
    """The cell mask of one target size, and the quads that draw over its covered cells."""

    def __init__(self, renderer, size: tuple[int, int]):
        self.renderer = renderer
        ctx = self.ctx = renderer.ctx
        self.size = tuple(int(s) for s in size)
        self.grid = (-(-self.size[0] // CELL), -(-self.size[1] // CELL))
        self.mask = ctx.texture(self.grid, 1, dtype="f1")
        self.mask.filter = (ctx.NEAREST, ctx.NEAREST)
        self.fbo = ctx.framebuffer(color_attachments=[self.mask])
        cols, rows = self.grid
        cell, corner = np.meshgrid(np.arange(cols * rows), np.arange(6), indexing="ij")
        quad = np.array([(0, 0), (1, 0), (1, 1), (0, 0), (1, 1), (0, 1)], np.float32)
        vertices = np.concatenate([np.stack([cell % cols, cell // cols], -1).reshape(-1, 2), quad[corner.reshape(-1)]],
                                  axis=1).astype(np.float32)
        self.buffer = ctx.buffer(vertices.tobytes())
        self._vaos: dict = {}

    def find(self, coverage, channel: int = 0, scale: int = 1, margin: int = 0) -> None:
        """Mark the cells where ``coverage`` (a texture ``scale`` times this size each way) is > 0 in
        ``channel``, within the cell or ``margin`` texels of coverage around it."""
        r = self.renderer
        program = r._program("fullscreen.vert", "cells.frag")
        draw_into(self.fbo, (0, 0, *self.grid))
        coverage.use(location=UNITS["t_coverage"])
        set_uniform(program, "u_cell", CELL * int(scale))
        set_uniform(program, "u_channel", int(channel))
        set_uniform(program, "u_margin", int(margin))
        r._fullscreen(program)

    def draw(self, program) -> None:
        """Draw ``program`` (cells.vert + a fragment shader reading gl_FragCoord) over the covered
        cells of the bound framebuffer, whose viewport must be this size."""
        r = self.renderer
        self.mask.use(location=UNITS["t_cells"])
        set_uniform(program, "u_cell", CELL)
        set_uniform(program, "u_viewport", (float(self.size[0]), float(self.size[1])))
        if id(program) not in self._vaos:
            self._vaos[id(program)] = self.ctx.vertex_array(program, [(self.buffer, "2f 2f", "in_cell", "in_corner")])
        self._vaos[id(program)].render()

    def forget_programs(self) -> None:
        """Drop the vertex arrays made for programs (before those programs are released)."""
        for vao in self._vaos.values():
            vao.release()
        self._vaos.clear()

    def read(self) -> np.ndarray:
        """The mask as (rows, columns) bool (tests)."""
        cols, rows = self.grid
        return np.frombuffer(self.mask.read(alignment=1), np.uint8).reshape(rows, cols) > 0

    def release(self) -> None:
        self.forget_programs()
        for obj in (self.buffer, self.fbo, self.mask):
            obj.release()
