"""What a face dataset needs beside each image: the camera (OpenCV's K and extrinsics), the lights in
world space, the landmarks projected (with visibility against the rendered depth) and the face-parsing
label map (the scene's UV-space labels looked up through the rendered UVs).

Conventions (docs/datasets.md): pixels as OpenCV counts them, the origin at the top-left corner of the
top-left pixel, x right, y down (the top-left pixel's centre is (0.5, 0.5)); camera axes x right, y down,
z forward (OpenCV); world space is the mesh's own (scene units; metres for the default head).
"""

from __future__ import annotations

import math

import numpy as np

from ..render.lighting import world_vector
from ..scene.camera import Camera

# OpenGL's camera looks down -z with y up; OpenCV's down +z with y down: the same rotation about x by 180
OPENGL_TO_OPENCV = np.diag([1.0, -1.0, -1.0, 1.0])
# a landmark is hidden when the rendered surface at its pixel is nearer than it by more than this (metres):
# a few pixels' worth of surface on a 512-pixel head, far less than a nose's or a lid's depth
VISIBILITY_TOLERANCE_M = 0.004


def intrinsics(camera: Camera, size) -> np.ndarray:
    """K (3x3, pixels): square pixels, the principal point at the image's centre."""
    w, h = size
    f = (h / 2.0) / math.tan(math.radians(camera.fov_y) / 2.0)
    return np.array([[f, 0.0, w / 2.0], [0.0, f, h / 2.0], [0.0, 0.0, 1.0]])


def world_to_camera(camera: Camera) -> np.ndarray:
    """The OpenCV extrinsics (4x4): world -> camera, x right, y down, z forward."""
    return OPENGL_TO_OPENCV @ camera.view_matrix()


def project(points: np.ndarray, camera: Camera, size) -> tuple[np.ndarray, np.ndarray]:
    """(xy in pixels, depth along the camera's z) of world points."""
    rt = world_to_camera(camera)
    local = np.asarray(points, np.float64) @ rt[:3, :3].T + rt[:3, 3]
    k = intrinsics(camera, size)
    z = local[:, 2]
    xy = (local @ k.T)[:, :2] / np.where(np.abs(z) > 1e-12, z, 1e-12)[:, None]
    return xy, z


def camera_record(camera: Camera, size) -> dict:
    return {
        "camera_intrinsics": intrinsics(camera, size).tolist(),
        "camera_world_to_camera": world_to_camera(camera).tolist(),
        "camera_world_to_camera_opengl": camera.view_matrix().tolist(),
        "camera_size": [int(size[0]), int(size[1])],
    }


def lights_record(lights, camera: Camera) -> list[dict]:
    """Each light in world space: a directional light's unit vector toward it, a point light's position."""
    out = []
    for light in lights:
        vector = [float(v) for v in world_vector(light, camera)]
        key = "position" if light.type == "point" else "direction"
        out.append({"type": light.type, key: vector, "color": [float(c) for c in light.color],
                    "intensity": float(light.intensity), "shadows": bool(light.shadows)})
    return out


def landmark_records(names, points: np.ndarray, camera: Camera, size, distance_m: np.ndarray,
                     units_per_meter: float) -> list[dict]:
    """Per landmark: name, xyz (world), xy (pixels), visible (inside the frame and not behind the head's
    own surface: its distance from the eye within VISIBILITY_TOLERANCE_M of the nearest the render has in
    the 3x3 pixels around it)."""
    xy, z = project(points, camera, size)
    w, h = size
    eye_distance = np.linalg.norm(points - camera.position, axis=1) / units_per_meter
    out = []
    for name, p, (x, y), depth, d in zip(names, points, xy, z, eye_distance):
        inside = depth > 0 and 0.0 <= x < w and 0.0 <= y < h
        visible = False
        if inside:
            col, row = int(x), int(y)
            window = distance_m[max(row - 1, 0): row + 2, max(col - 1, 0): col + 2]
            drawn = window[window > 0]
            visible = bool(drawn.size and np.abs(drawn - d).min() <= VISIBILITY_TOLERANCE_M)
        out.append({"name": name, "xyz": [float(v) for v in p], "xy": [float(x), float(y)], "visible": visible})
    return out


def label_map(uv: np.ndarray, mask: np.ndarray, labels: np.ndarray) -> np.ndarray:
    """(H, W) uint8 face-parsing ids: the UV-space label image at each pixel's texture coordinate (its
    nearest texel: ids are not blended), 0 (background) where the skin covers under half the pixel."""
    h, w = labels.shape[:2]
    u = np.clip(np.floor(np.nan_to_num(uv[..., 0]) % 1.0 * w), 0, w - 1).astype(np.int64)
    v = np.clip(np.floor(np.nan_to_num(uv[..., 1]) % 1.0 * h), 0, h - 1).astype(np.int64)
    ids = labels[v, u, 0]
    return np.where(mask >= 0.5, ids, 0).astype(np.uint8)
