"""The ``Frame`` uniform block: camera, lights, shadows, scene facts; declared and packed from here."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import DermisError
from ..scene.lights import MAX_LIGHTS  # the block's light array has this many slots
from .std140 import Block, Field

MAX_SHADOW_MAPS = 2   # shadow maps side by side in one depth atlas (skin_shadow.glsl)
LIGHT_DIRECTIONAL, LIGHT_POINT = 0.0, 1.0   # u_light_vector.w

FRAME = Block("Frame", 1, (
    Field("u_view_proj", "mat4", "world -> clip"),
    Field("u_shadow_matrix", "mat4", "world -> [0, 1]^3 of each shadow map", MAX_SHADOW_MAPS, "MAX_SHADOW_MAPS"),
    Field("u_camera_pos", "vec4", "xyz: eye position, world space"),
    Field("u_light_vector", "vec4", "xyz: direction toward the light (w = LIGHT_DIRECTIONAL) or its position "
                                    "(w = LIGHT_POINT)", MAX_LIGHTS, "MAX_LIGHTS"),
    Field("u_light_radiance", "vec4", "rgb: colour x intensity, linear", MAX_LIGHTS, "MAX_LIGHTS"),
    Field("u_scene", "vec4", "x: units per metre, y: light count, z: layer index"),
    Field("u_object_forward", "vec4", "xyz: the way the head faces (Eq. 3's objectOrientation)"),
    Field("u_env_mean", "vec4", "rgb: mean of the diffuse cube (contrast pivot); a: of the reflection cube"),
    Field("u_shadow_texel", "vec4", "x, y: world size of one texel of shadow map 0, 1"),
    Field("u_shadow_light", "vec4", "x, y: the light shadow map 0, 1 belongs to; z: maps in use"),
    Field("u_env_sh", "vec4", "rgb: SH9 of the environment's E(n)/pi (cosine-convolved)", 9),
    Field("u_inv_view_proj", "mat4", "clip -> world: the view rays of a visibility buffer's pixels"),
    Field("u_shadow_inverse", "mat4", "[0, 1]^3 of each shadow map -> world (transmittance's depths)",
          MAX_SHADOW_MAPS, "MAX_SHADOW_MAPS"),
    Field("u_skin_shape_mm", "vec4", "rgb: the skin profile's shape length d per channel, mm"),
    Field("u_expression_wrinkles", "vec4", "how folded each wrinkle region is (animation/expressions.py)"),
    Field("u_expression_blood", "vec4", "the haemoglobin change in each blood-flow region"),
))
assert MAX_SHADOW_MAPS <= 2, "u_shadow_texel and u_shadow_light hold two maps' facts"


def glsl_defines() -> str:
    """The block's array lengths and light kinds, for every program."""
    return "\n".join((f"#define MAX_LIGHTS {MAX_LIGHTS}", f"#define MAX_SHADOW_MAPS {MAX_SHADOW_MAPS}",
                      f"#define LIGHT_DIRECTIONAL {LIGHT_DIRECTIONAL:.1f}", f"#define LIGHT_POINT {LIGHT_POINT:.1f}"))


@dataclass(frozen=True)
class FrameLight:
    """A light resolved for one frame: world-space vector, radiance, shadow map slot (-1 none)."""

    is_point: bool
    vector: np.ndarray
    radiance: np.ndarray
    shadow_slot: int


def _vec4(values, w: float = 0.0) -> np.ndarray:
    return np.array([*values, w][:4], np.float32)


def _light_rows(lights: list[FrameLight]) -> tuple[np.ndarray, np.ndarray]:
    vectors = np.zeros((MAX_LIGHTS, 4), np.float32)
    radiance = np.zeros((MAX_LIGHTS, 4), np.float32)
    for i, light in enumerate(lights):
        vectors[i] = _vec4(light.vector, LIGHT_POINT if light.is_point else LIGHT_DIRECTIONAL)
        radiance[i] = _vec4(light.radiance)
    return vectors, radiance


def _shadow_rows(lights: list[FrameLight], shadow_matrices, shadow_texels):
    """Each map's matrix and its inverse (identity where unused), texel size, and owning light."""
    matrices = np.tile(np.identity(4, np.float32), (MAX_SHADOW_MAPS, 1, 1))
    inverses = matrices.copy()
    texels = np.zeros(4, np.float32)
    owners = np.full(4, -1.0, np.float32)  # x, y: the light each map belongs to; z: maps in use
    for i, light in enumerate(lights):
        if light.shadow_slot >= 0:
            owners[light.shadow_slot] = i
    owners[2] = len(shadow_matrices)
    for slot, (matrix, texel) in enumerate(zip(shadow_matrices, shadow_texels)):
        matrices[slot] = matrix
        inverses[slot] = np.linalg.inv(np.asarray(matrix, np.float64))
        texels[slot] = texel
    return matrices, inverses, texels, owners


def pack_frame(view_proj, camera_pos, lights: list[FrameLight], units_per_meter: float, layer_index: int,
               shadow_matrices=(), shadow_texels=(), object_forward=(0.0, 0.0, 1.0), env_mean=(0, 0, 0, 0),
               env_sh=None, skin_shape_mm=(1.0, 1.0, 1.0), expression=((0.0,) * 4, (0.0,) * 4)) -> bytes:
    if len(lights) > MAX_LIGHTS:
        raise DermisError(f"the scene has {len(lights)} lights; dermis shades at most {MAX_LIGHTS}")
    vectors, radiance = _light_rows(lights)
    matrices, inverses, texels, owners = _shadow_rows(lights, shadow_matrices, shadow_texels)
    sh = np.zeros((9, 4), np.float32)
    if env_sh is not None:
        sh[:, :3] = env_sh
    return FRAME.pack({
        "u_view_proj": view_proj,
        "u_shadow_matrix": matrices,
        "u_camera_pos": _vec4(camera_pos, 1.0),
        "u_light_vector": vectors,
        "u_light_radiance": radiance,
        "u_scene": (units_per_meter, len(lights), layer_index, 0.0),
        "u_object_forward": _vec4(object_forward),
        "u_env_mean": env_mean,
        "u_shadow_texel": texels,
        "u_shadow_light": owners,
        "u_env_sh": sh,
        "u_inv_view_proj": np.linalg.inv(np.asarray(view_proj, np.float64)),
        "u_shadow_inverse": inverses,
        "u_skin_shape_mm": _vec4(skin_shape_mm),
        "u_expression_wrinkles": np.asarray(expression[0], np.float32),
        "u_expression_blood": np.asarray(expression[1], np.float32),
    })
