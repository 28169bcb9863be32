"""Every texture a shader samples: its GLSL name and type, and the texture unit it is bound to.

One table: the declarations every program gets (render/prelude.py), the units the renderer binds
textures to and sets the samplers to, and the map packs' names all come from it. A name declared
here is declared nowhere in GLSL.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import MappingProxyType

from ..scene.maps import MAP_KINDS


@dataclass(frozen=True)
class Sampler:
    name: str
    glsl_type: str
    doc: str
    fetched: bool = False  # read by texelFetch only: it needs no sampler state (see UNITS)


def sampler_name(kind: str) -> str:
    """GLSL sampler uniform of a map kind: ``normal-blurred`` -> ``t_normal_blurred``."""
    return "t_" + kind.replace("-", "_")


# the map kinds as the scene gives them (sRGB ones decode to linear when sampled)
_MAPS = tuple(Sampler(sampler_name(kind), "sampler2D", spec.doc) for kind, spec in MAP_KINDS.items())
NORMAL_PACK, SURFACE_PACK, MASK_PACK = "t_normal_pack", "t_surface_pack", "t_mask_pack"
_OWN = (
    Sampler("t_ramps", "sampler2D", "§3.2 and §5.1 colour gradients, a row each (render/ramps.py)"),
    Sampler("t_pre_integrated", "sampler2D", "the pre-integrated diffuse by N.L and curvature, per channel"),
    Sampler("t_shadow_penumbra", "sampler2D", "the profile's shadow-edge response by penumbra width"),
    Sampler("t_sss_kernel", "sampler2D", "n x 1: rgb the separable SSS weights per channel, a the offset in mm", fetched=True),
    Sampler("t_sss_source", "sampler2D", "rgb: diffuse light times coverage; a: distance to the eye (0: none)", fetched=True),
    Sampler("t_env_radiance", "samplerCube", "environment radiance, mip-mapped: coarse levels are the blurred cube"),
    Sampler("t_hdr", "sampler2D", "premultiplied linear colour, a = coverage"),
    Sampler("t_hdr_ms", "sampler2DMS", "the same, multisampled (drawing forward)", fetched=True),
    Sampler("t_ts_light", "sampler2D", "§6 texture-space light: rgb light, a coverage"),
    Sampler("t_ts_mask", "sampler2D", "§6 r = blur mask, g/b = mm per texel along u/v, a = coverage", fetched=True),
    Sampler("t_ts_dilation", "sampler2D", "where each texel past the islands takes its light from", fetched=True),
    Sampler("t_post_mask", "sampler2D", "r: Eq. 4's translucency factor; gba: the exit filter sqrt(albedo), times coverage", fetched=True),
    Sampler("t_shadow_atlas", "sampler2DShadow", "§3.3 the shadow maps side by side, MAX_SHADOW_MAPS wide (compared)"),
    Sampler("t_shadow_depth", "sampler2D", "the same atlas' depths as numbers (no comparison; transmittance)"),
    Sampler(NORMAL_PACK, "sampler2D", "rg: detail normal (normal map + bump), ba: blurred normal (map_packs.py)"),
    Sampler(SURFACE_PACK, "sampler2D", "oiliness, diffuse roughness, AO, perspiration noise"),
    Sampler(MASK_PACK, "sampler2D", "ear mask, nose mask, height, curvature"),
    Sampler("t_visibility", "sampler2D", "triangle ids, one sample", fetched=True),
    Sampler("t_visibility_ms", "sampler2DMS", "triangle ids, several samples", fetched=True),
    Sampler("t_vertices", "sampler2D", "3 texels a vertex: the vertex buffer's own 12 floats (render/vertex_layout.py)", fetched=True),
    Sampler("t_triangles", "sampler2D", "1 texel a triangle: its 3 vertex indices (exact floats)", fetched=True),
    Sampler("t_morphs", "sampler2D", "3 texels a target's vertex: position, normal, tangent deltas (render/item_tables.py)", fetched=True),
    Sampler("t_slots", "sampler2D", "3 texels a skin slot: the rows of its world x inverse-bind matrix", fetched=True),
    Sampler("t_coverage", "sampler2D", "> 0 where covered (cells.frag)", fetched=True),
    Sampler("t_cells", "sampler2D", "the screen cells a pass draws over (cells.vert)", fetched=True),
    Sampler("t_half_light", "sampler2D", "rgb: the half-rate diffuse light, a: 1 where a surface was shaded", fetched=True),
    Sampler("t_half_visibility", "sampler2D", "each light's sharp shadow at half rate", fetched=True),
    Sampler("t_half_geometry", "sampler2D", "xyz: the half-rate geometric normal, a: its distance to the eye", fetched=True),
)
SAMPLERS: tuple[Sampler, ...] = _MAPS + _OWN
# Units: the filtered samplers first, the fetched after. A texture unit past 31 has no sampler state on Mesa's
# llvmpipe (32 a stage; a filtered lookup there reads wrong), while texelFetch needs none: so the filtered
# ones must stay below FILTERED_UNITS (tests/test_gpu_schema.py), and the fetched tables take the units after.
FILTERED_UNITS = 32
UNITS = MappingProxyType({s.name: unit for unit, s in enumerate(
    [s for s in SAMPLERS if not s.fetched] + [s for s in SAMPLERS if s.fetched])})
MAP_UNITS = MappingProxyType({kind: UNITS[sampler_name(kind)] for kind in MAP_KINDS})


def glsl_declarations() -> str:
    return "\n".join(f"uniform {s.glsl_type} {s.name};  // {s.doc}" for s in SAMPLERS)
