"""Per-frame light setup (numpy, no GL): camera-space rigs to world, shadow-map projections."""

from __future__ import annotations

import numpy as np

from ..scene.camera import Camera, cross3, look_at, norm3, orthographic, perspective
from ..scene.lights import Light
from .frame_block import MAX_SHADOW_MAPS, FrameLight

# [-1, 1] clip space to [0, 1] texture space and depth
_TO_UNIT = np.array([[0.5, 0, 0, 0.5], [0, 0.5, 0, 0.5], [0, 0, 0.5, 0.5], [0, 0, 0, 1.0]])


def camera_basis(camera: Camera) -> np.ndarray:
    """Columns: the camera's right, up and back (toward the viewer) axes in world space."""
    back = camera.position - camera.target
    back = back / norm3(back)
    right = cross3(camera.up, back)
    right = right / norm3(right)
    return np.array([right, cross3(back, right), back]).T


def world_vector(light: Light, camera: Camera, basis: np.ndarray | None = None) -> np.ndarray:
    """The light's direction (toward it) or position in world space; ``basis`` is
    camera_basis(camera), when the caller has it already."""
    v = np.asarray(light.vector, np.float64)
    if light.space == "camera":
        v = (camera_basis(camera) if basis is None else basis) @ v
        if light.type == "point":
            v = v + camera.target
    return v if light.type == "point" else v / norm3(v)


def shadow_projection(light_vector: np.ndarray, is_point: bool, center: np.ndarray, radius: float,
                      size: int) -> tuple[np.ndarray, np.ndarray, float]:
    """(light view-projection, world -> [0,1]^3 shadow matrix, world size of one texel at the centre)."""
    if is_point:
        eye = light_vector
        distance = max(norm3(eye - center), radius * 1.05)
        half_angle = np.degrees(np.arcsin(min(radius / distance, 0.999)))
        proj = perspective(2.0 * half_angle, 1.0, max(distance - radius, 1e-3 * radius), distance + radius)
        texel = 2.0 * radius / size
    else:
        eye = center + light_vector * radius * 2.0
        proj = orthographic(radius, radius, radius, radius * 3.0)
        texel = 2.0 * radius / size
    direction = center - eye
    up = (0.0, 1.0, 0.0) if abs(direction[1]) < 0.99 * norm3(direction) else (0.0, 0.0, 1.0)
    view_proj = proj @ look_at(eye, center, up)
    return view_proj, _TO_UNIT @ view_proj, texel


def frame_lights(lights, camera: Camera, center, radius, shadow_size: int, shadows_on: bool):
    """Resolve the scene's lights for a frame; the first MAX_SHADOW_MAPS shadowing lights get maps."""
    resolved, projections = [], []
    basis = camera_basis(camera)
    for light in lights:
        vector = world_vector(light, camera, basis)
        slot = -1
        if shadows_on and light.shadows and len(projections) < MAX_SHADOW_MAPS:
            slot = len(projections)
            projections.append(shadow_projection(vector, light.type == "point", center, radius, shadow_size))
        radiance = np.asarray(light.color, np.float64) * light.intensity
        resolved.append(FrameLight(light.type == "point", vector, radiance, slot))
    return resolved, projections
