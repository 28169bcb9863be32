"""The GLSL uniform block of skin parameters, generated from the parameter table.

No parameter is ever named by hand in GLSL: the block's declaration and its
std140 byte layout both come from :data:`dermis.params.PARAMETERS`. A parameter
``specular_power`` is ``u_specular_power`` in the shaders.
"""

from __future__ import annotations

import numpy as np

from ..params import LAYERS, PARAMETERS, Params

BLOCK_NAME = "SkinParams"
BLOCK_BINDING = 0


def _layout() -> tuple[dict[str, int], int]:
    """std140 offsets in floats: a float aligns to 4 bytes, a vec3 to 16."""
    offsets, cursor = {}, 0
    # colours first so floats pack into their padding-free tail
    for p in sorted(PARAMETERS, key=lambda p: p.kind != "color"):
        align = 4 if p.kind == "color" else 1
        cursor = -(-cursor // align) * align
        offsets[p.name] = cursor
        cursor += 4 if p.kind == "color" else 1  # a vec3 occupies a full 16-byte slot here
    size = -(-cursor // 4) * 4
    return offsets, size


OFFSETS, BLOCK_FLOATS = _layout()


def glsl_declaration() -> str:
    members = []
    for p in sorted(PARAMETERS, key=lambda p: OFFSETS[p.name]):
        pad = "    float _pad_{0};".format(p.name) if p.kind == "color" else ""
        members.append(f"    {p.glsl_type} u_{p.name};  // {p.doc}" + (f"\n{pad}" if pad else ""))
    body = "\n".join(members)
    return f"layout(std140) uniform {BLOCK_NAME} {{\n{body}\n}};"


def layer_defines() -> str:
    """``#define LAYER_<NAME> <index>`` for every layer of the table."""
    return "\n".join(f"#define LAYER_{l.name.upper().replace('-', '_')} {i}" for i, l in enumerate(LAYERS))


def prelude() -> str:
    """What every program gets after its #version line: the parameter block and layer indices."""
    from ..optics.pre_integrated import MAX_CURVATURE_PER_MM
    from ..optics.shadow_penumbra import PENUMBRA_MM_RANGE

    constants = (f"#define MAX_CURVATURE_PER_MM {MAX_CURVATURE_PER_MM:.6f}\n"
                 f"#define PENUMBRA_MM_RANGE vec2({PENUMBRA_MM_RANGE[0]:.6f}, {PENUMBRA_MM_RANGE[1]:.6f})")
    return glsl_declaration() + "\n" + layer_defines() + "\n" + constants


def pack(params: Params) -> bytes:
    data = np.zeros(BLOCK_FLOATS, np.float32)
    for name, value in params.values().items():
        o = OFFSETS[name]
        if isinstance(value, tuple):
            data[o : o + 3] = value
        else:
            data[o] = value
    return data.tobytes()
