"""The ``SkinParams`` uniform block, generated from the parameter table.

No parameter is ever named by hand in GLSL: the block's declaration and its std140 layout both
come from :data:`dermis.params.PARAMETERS`. A parameter ``specular_power`` is ``u_specular_power``
in the shaders.
"""

from __future__ import annotations

from ..params import PARAMETERS, Params
from .std140 import Block, Field

SKIN_PARAMS = Block("SkinParams", 0, tuple(
    # colours first, so the floats fill the tail of the last vec3 and then pack four to a vec4
    Field(f"u_{p.name}", p.glsl_type, p.doc) for p in sorted(PARAMETERS, key=lambda p: not p.per_channel)))
BLOCK_NAME, BLOCK_BINDING = SKIN_PARAMS.name, SKIN_PARAMS.binding


def glsl_declaration() -> str:
    return SKIN_PARAMS.glsl()


def pack(params: Params) -> bytes:
    return SKIN_PARAMS.pack({f"u_{name}": value for name, value in params.values().items()})
