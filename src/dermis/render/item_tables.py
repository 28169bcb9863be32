"""Lookup tables of items (vertices, triangles, morph deltas, skin slots) as RGBA32F textures: each item k
texels side by side, TABLE_ROW items a row, read back with texelFetch by ``table_texel`` (shaders/
item_tables.glsl). One layout for the visibility buffer's tables and the deformation's."""

from __future__ import annotations

import numpy as np

TABLE_ROW = 1024  # items a row: the tables stay within any driver's largest texture for millions of items


def table_rows(count: int, row: int = TABLE_ROW) -> int:
    return max(1, -(-int(count) // row))


def table_bytes(items: np.ndarray, row: int = TABLE_ROW) -> bytes:
    """(N, k, 4) float32 items padded with zeros to whole rows."""
    n, k, _ = items.shape
    padded = np.zeros((table_rows(n, row) * row, k, 4), np.float32)
    padded[:n] = items
    return padded.tobytes()


def table_texture(ctx, items: np.ndarray, row: int = TABLE_ROW):
    """(N, k, 4) float32 items as an RGBA32F texture of ``row`` items (k texels each) a row, unfiltered."""
    n, k, _ = items.shape
    texture = ctx.texture((row * k, table_rows(n, row)), 4, table_bytes(items, row), dtype="f4")
    texture.filter = (ctx.NEAREST, ctx.NEAREST)
    return texture
