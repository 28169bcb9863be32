"""The ``Frame`` uniform block (shaders/frame.glsl): camera, lights, scene facts, std140."""

from __future__ import annotations

import numpy as np

from ..errors import DermisError

MAX_LIGHTS = 4
BLOCK_NAME = "Frame"
BLOCK_BINDING = 1


def pack_frame(view_proj: np.ndarray, camera_pos, lights, units_per_meter: float, layer_index: int,
               object_forward=(0.0, 0.0, 1.0)) -> bytes:
    if len(lights) > MAX_LIGHTS:
        raise DermisError(f"the scene has {len(lights)} lights; dermis shades at most {MAX_LIGHTS}")
    vectors = np.zeros((MAX_LIGHTS, 4), np.float32)
    radiance = np.zeros((MAX_LIGHTS, 4), np.float32)
    for i, light in enumerate(lights):
        vectors[i, :3] = light.vector
        vectors[i, 3] = 1.0 if light.type == "point" else 0.0
        radiance[i, :3] = np.asarray(light.color) * light.intensity
    parts = [
        np.asarray(view_proj, np.float32).T.reshape(-1),  # std140 mat4 is column-major
        np.array([*camera_pos, 1.0], np.float32),
        vectors.reshape(-1),
        radiance.reshape(-1),
        np.array([units_per_meter, len(lights), layer_index, 0.0], np.float32),
        np.array([*object_forward, 0.0], np.float32),
    ]
    return np.concatenate(parts).astype(np.float32).tobytes()
