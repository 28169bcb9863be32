"""The ``Frame`` uniform block (shaders/frame.glsl): camera, lights, shadows, std140."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import DermisError
from ..scene.lights import MAX_LIGHTS  # the block's light array has this many slots
MAX_SHADOW_MAPS = 2
BLOCK_NAME = "Frame"
BLOCK_BINDING = 1


@dataclass(frozen=True)
class FrameLight:
    """A light resolved for one frame: world-space vector, radiance, shadow map slot (-1 none)."""

    is_point: bool
    vector: np.ndarray
    radiance: np.ndarray
    shadow_slot: int


_IDENTITIES = np.tile(np.identity(4, np.float32), (MAX_SHADOW_MAPS, 1, 1))


def _sh_rows(env_sh) -> np.ndarray:
    """The SH9 coefficients as nine std140 vec4 rows."""
    rows = np.zeros((9, 4), np.float32)
    if env_sh is not None:
        rows[:, :3] = env_sh
    return rows.reshape(-1)


def pack_frame(view_proj, camera_pos, lights: list[FrameLight], units_per_meter: float, layer_index: int,
               shadow_matrices=(), shadow_texels=(), object_forward=(0.0, 0.0, 1.0), env_mean=(0, 0, 0, 0),
               env_sh=None, skin_shape_mm=(1.0, 1.0, 1.0), skin_rd=(1.0, 1.0, 1.0),
               pigment_scale=(1.0, 1.0, 1.0)) -> bytes:
    if len(lights) > MAX_LIGHTS:
        raise DermisError(f"the scene has {len(lights)} lights; dermis shades at most {MAX_LIGHTS}")
    vectors = np.zeros((MAX_LIGHTS, 4), np.float32)
    radiance = np.zeros((MAX_LIGHTS, 4), np.float32)
    for i, light in enumerate(lights):
        vectors[i] = (*light.vector, 1.0 if light.is_point else 0.0)
        radiance[i] = (*light.radiance, 0.0)
    shadows = _IDENTITIES.copy()
    inverses = _IDENTITIES.copy()
    texels = np.zeros(4, np.float32)
    owners = np.full(4, -1.0, np.float32)  # x, y: the light each map belongs to; z: maps in use
    for i, light in enumerate(lights):
        if light.shadow_slot >= 0:
            owners[light.shadow_slot] = i
    owners[2] = len(shadow_matrices)
    for slot, (matrix, texel) in enumerate(zip(shadow_matrices, shadow_texels)):
        shadows[slot] = matrix
        inverses[slot] = np.linalg.inv(np.asarray(matrix, np.float64))
        texels[slot] = texel
    parts = [
        np.asarray(view_proj, np.float32).T.reshape(-1),  # std140 mat4 is column-major
        np.transpose(shadows, (0, 2, 1)).reshape(-1),
        np.array([*camera_pos, 1.0], np.float32),
        vectors.reshape(-1),
        radiance.reshape(-1),
        np.array([units_per_meter, len(lights), layer_index, 0.0], np.float32),
        np.array([*object_forward, 0.0], np.float32),
        np.asarray(env_mean, np.float32),
        texels,
        owners,
        _sh_rows(env_sh),
        np.linalg.inv(np.asarray(view_proj, np.float64)).astype(np.float32).T.reshape(-1),
        np.transpose(inverses, (0, 2, 1)).reshape(-1),
        np.array([*skin_shape_mm, 0.0], np.float32),
        np.array([*skin_rd, 0.0], np.float32),
        np.array([*pigment_scale, 0.0], np.float32),
    ]
    return np.concatenate(parts).astype(np.float32).tobytes()
