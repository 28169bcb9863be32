"""Directions by azimuth and elevation, and a camera orbiting its target: one convention for the viewer's
orbit and key light and for the batch renderer's camera and light axes (numpy only).

Azimuth 0 looks along +Z (from the front), +90 degrees from +X; elevation is toward +Y.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from .camera import CameraSpec

PITCH_LIMIT = math.radians(88.0)  # an orbit stops short of the poles, where "up" would flip
LIGHT_ELEVATION_LIMIT = 89.9  # degrees: a light straight overhead has no azimuth to come back to


def direction(yaw: float, pitch: float) -> np.ndarray:
    """The unit vector at ``yaw`` around +Y (0 along +Z, pi/2 along +X) and ``pitch`` above the horizon, radians."""
    return np.array([math.sin(yaw) * math.cos(pitch), math.sin(pitch), math.cos(yaw) * math.cos(pitch)])


def angles(vector) -> tuple[float, float]:
    """(azimuth, elevation) in degrees of a direction (any length)."""
    v = np.asarray(vector, np.float64)
    v = v / (float(np.linalg.norm(v)) or 1.0)
    return math.degrees(math.atan2(v[0], v[2])), math.degrees(math.asin(max(-1.0, min(1.0, float(v[1])))))


def light_vector(azimuth: float, elevation: float, length: float = 1.0) -> tuple[float, float, float]:
    """The inverse of :func:`angles`, scaled to ``length``: where a light at these angles lies."""
    el = max(-LIGHT_ELEVATION_LIMIT, min(LIGHT_ELEVATION_LIMIT, elevation))
    return tuple(float(v) * length for v in direction(math.radians(azimuth), math.radians(el)))


@dataclass
class Orbit:
    """A camera circling ``target`` at ``distance``; yaw around +Y, pitch above the horizon (radians)."""

    target: np.ndarray
    distance: float
    yaw: float = 0.0
    pitch: float = 0.0
    min_distance: float = 1e-3
    max_distance: float = 1e6

    @classmethod
    def looking(cls, position, target, zoom_range: float = 20.0):
        """The orbit whose camera is at ``position`` looking at ``target``; zoom within a factor of ``zoom_range``."""
        position, target = np.asarray(position, np.float64), np.asarray(target, np.float64)
        offset = position - target
        distance = float(np.linalg.norm(offset)) or 1.0
        azimuth, elevation = angles(offset)
        orbit = cls(target.copy(), distance, math.radians(azimuth), 0.0, distance / zoom_range, distance * zoom_range)
        orbit.turn(0.0, math.radians(elevation))
        return orbit

    def turn(self, d_yaw: float, d_pitch: float) -> None:
        """Orbit by ``d_yaw`` and ``d_pitch`` radians; the yaw wraps to [-pi, pi), the pitch stops at the limit."""
        self.yaw = (self.yaw + d_yaw + math.pi) % (2.0 * math.pi) - math.pi
        self.pitch = max(-PITCH_LIMIT, min(PITCH_LIMIT, self.pitch + d_pitch))

    def position(self) -> np.ndarray:
        return self.target + direction(self.yaw, self.pitch) * self.distance

    def basis(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(right, up, back) of the camera in world space."""
        back = direction(self.yaw, self.pitch)
        right = np.cross(np.array([0.0, 1.0, 0.0]), back)
        right /= np.linalg.norm(right)
        return right, np.cross(back, right), back

    def spec(self, base: CameraSpec) -> CameraSpec:
        """``base`` with this orbit's position and target (what the renderer frames)."""
        return replace(base, position=tuple(float(v) for v in self.position()),
                       target=tuple(float(v) for v in self.target))


def orbit_camera(camera, base: CameraSpec, azimuth: float, elevation: float) -> CameraSpec:
    """``camera`` (a framed :class:`~dermis.scene.camera.Camera`) turned ``azimuth`` degrees around its target's
    up axis, then raised ``elevation`` degrees: same distance, same target, ``base``'s view and field of view."""
    orbit = Orbit.looking(camera.position, camera.target)
    orbit.turn(math.radians(azimuth), math.radians(elevation))
    return orbit.spec(replace(base, fov_y=camera.fov_y))
