"""The one layout of a vertex on the GPU: the vertex buffer every pass draws from, the visibility buffer's
vertex table, and what the GPU deformation writes are the same twelve floats.

    position.xyz  normal.xyz  tangent.xyzw  uv.xy      (3 RGBA32F texels in the table)

Because the bytes are the same, a deformed frame is one transform-feedback pass into the vertex buffer and
one copy of that buffer into the table texture (render/deformer.py). The GLSL that reads a vertex back out
of the table's texels is generated from ``FIELDS`` here, so a field moved on one side moves on the other.
"""

from __future__ import annotations

import numpy as np

FIELDS = (("position", 3), ("normal", 3), ("tangent", 4), ("uv", 2))
FLOATS = sum(width for _, width in FIELDS)  # 12
TEXELS = FLOATS // 4  # 3 RGBA texels a vertex in the table
FORMAT = " ".join(f"{width}f" for _, width in FIELDS)  # moderngl's buffer format
ATTRIBUTES = tuple(f"in_{name}" for name, _ in FIELDS)  # the vertex shaders' inputs
VARYINGS = tuple(f"out_{name}" for name, _ in FIELDS)  # what the deformation writes (transform feedback)
_GLSL_TYPES = {1: "float", 2: "vec2", 3: "vec3", 4: "vec4"}


def interleave(positions, normals, tangents, uvs, rows_of: int = 1) -> np.ndarray:
    """(N', 12) float32 in ``FIELDS`` order; N' is N rounded up to a multiple of ``rows_of`` (zeros after)."""
    n = len(positions)
    out = np.zeros((-(-n // rows_of) * rows_of, FLOATS), np.float32)
    start = 0
    for value, (_, width) in zip((positions, normals, tangents, uvs), FIELDS):
        out[:n, start : start + width] = value
        start += width
    return out


def glsl_unpack() -> str:
    """``TableVertex unpack_vertex(vec4 t[3])``: a vertex from its table texels, generated from FIELDS."""
    lines = ["struct TableVertex {"] + [f"    {_GLSL_TYPES[w]} {name};" for name, w in FIELDS] + ["};",
             f"TableVertex unpack_vertex(vec4 t[{TEXELS}]) {{", "    TableVertex v;"]
    start = 0
    for name, width in FIELDS:
        parts = [f"t[{i // 4}].{'xyzw'[i % 4]}" for i in range(start, start + width)]
        lines.append(f"    v.{name} = {_GLSL_TYPES[width]}({', '.join(parts)});")
        start += width
    return "\n".join(lines + ["    return v;", "}"])
