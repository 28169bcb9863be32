"""What every program gets after its #version line: every CPU-GPU contract, generated.

The parameter block (uniforms.py), the frame block with its array lengths (frame_block.py), the
samplers (samplers.py), the layer indices, the tables' ranges and the vertex table's reader
(vertex_layout.py): the GLSL never declares them
itself, so a layout changed on the Python side changes the shaders with it.
"""

from __future__ import annotations

from functools import lru_cache

from ..optics.blood_flow import HAEMOGLOBIN_ABSORBANCE, OPTICAL_DEPTH
from ..optics.pre_integrated import MAX_CURVATURE_IN_D, MAX_CURVATURE_PER_MM
from ..optics.shadow_penumbra import PENUMBRA_MM_RANGE
from ..optics.transmittance import SCATTER_LENGTH_FIT, TRANSMITTANCE_EXIT
from ..params import LAYERS
from . import uniforms
from .frame_block import FRAME, glsl_defines
from .samplers import glsl_declarations
from .vertex_layout import TEXELS, glsl_unpack


def layer_defines() -> str:
    """``#define LAYER_<NAME> <index>`` for every layer of the table."""
    return "\n".join(f"#define LAYER_{l.name.upper().replace('-', '_')} {i}" for i, l in enumerate(LAYERS))


@lru_cache(maxsize=1)
def prelude() -> str:
    constants = (f"#define MAX_CURVATURE_PER_MM {MAX_CURVATURE_PER_MM:.6f}\n"
                 f"#define MAX_CURVATURE_IN_D {MAX_CURVATURE_IN_D:.6f}\n"
                 f"#define PENUMBRA_MM_RANGE vec2({PENUMBRA_MM_RANGE[0]:.6f}, {PENUMBRA_MM_RANGE[1]:.6f})\n"
                 f"#define TRANSMITTANCE_EXIT {TRANSMITTANCE_EXIT:.6f}\n"
                 f"#define SCATTER_LENGTH_FIT {SCATTER_LENGTH_FIT:.6f}\n"
                 f"#define VERTEX_TEXELS {TEXELS}\n"
                 f"#define HAEMOGLOBIN_ABSORBANCE vec3({', '.join(f'{v:.6f}' for v in HAEMOGLOBIN_ABSORBANCE)})\n"
                 f"#define BLOOD_OPTICAL_DEPTH {OPTICAL_DEPTH:.6f}")
    return "\n".join((glsl_defines(), uniforms.glsl_declaration(), FRAME.glsl(), glsl_declarations(),
                      layer_defines(), constants, glsl_unpack()))
