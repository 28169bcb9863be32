"""Orbit camera and light-direction math for the viewer (numpy only, no GL, no window)."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ..scene.camera import VIEW_DIRECTIONS, CameraSpec

PITCH_LIMIT = math.radians(88.0)  # short of the poles, where "up" would flip
ORBIT_SPEED = 0.01  # radians per pixel dragged
ZOOM_STEP = 0.9  # distance factor per wheel notch
LIGHT_SPEED = 0.5  # degrees per pixel dragged
VIEW_ORDER = ("front", "left", "right", "back")  # keys 1-4 and the panel's view buttons
assert set(VIEW_ORDER) == set(VIEW_DIRECTIONS)


def _direction(yaw: float, pitch: float) -> np.ndarray:
    """Unit vector from the target toward the camera; yaw 0 looks from +Z (the front), +90° from +X."""
    return np.array([math.sin(yaw) * math.cos(pitch), math.sin(pitch), math.cos(yaw) * math.cos(pitch)])


@dataclass
class Orbit:
    """A camera circling ``target`` at ``distance``; yaw around +Y, pitch above the horizon."""

    target: np.ndarray
    distance: float
    yaw: float = 0.0
    pitch: float = 0.0
    min_distance: float = 1e-3
    max_distance: float = 1e6

    @classmethod
    def looking(cls, position, target, zoom_range: float = 20.0) -> "Orbit":
        """The orbit whose camera is at ``position`` looking at ``target``; zoom within a factor of ``zoom_range``."""
        position, target = np.asarray(position, np.float64), np.asarray(target, np.float64)
        offset = position - target
        distance = float(np.linalg.norm(offset)) or 1.0
        d = offset / distance
        pitch = math.asin(max(-1.0, min(1.0, float(d[1]))))
        yaw = math.atan2(float(d[0]), float(d[2]))
        orbit = cls(target.copy(), distance, yaw, 0.0, distance / zoom_range, distance * zoom_range)
        orbit.pitch = max(-PITCH_LIMIT, min(PITCH_LIMIT, pitch))
        return orbit

    def position(self) -> np.ndarray:
        return self.target + _direction(self.yaw, self.pitch) * self.distance

    def basis(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(right, up, back) of the camera in world space."""
        back = _direction(self.yaw, self.pitch)
        right = np.cross(np.array([0.0, 1.0, 0.0]), back)
        right /= np.linalg.norm(right)
        return right, np.cross(back, right), back

    def rotate(self, dx: float, dy: float) -> None:
        """Orbit by a mouse drag of (dx, dy) pixels: right turns the head to the right, down looks from above."""
        self.yaw = (self.yaw - dx * ORBIT_SPEED + math.pi) % (2.0 * math.pi) - math.pi
        self.pitch = max(-PITCH_LIMIT, min(PITCH_LIMIT, self.pitch + dy * ORBIT_SPEED))

    def zoom(self, notches: float) -> None:
        """Move closer (positive notches, wheel up) or farther."""
        self.distance = max(self.min_distance, min(self.max_distance, self.distance * ZOOM_STEP ** notches))

    def pan(self, dx: float, dy: float, viewport_height: int, fov_y: float) -> None:
        """Slide the target so the head follows the mouse by (dx, dy) pixels."""
        per_pixel = 2.0 * self.distance * math.tan(math.radians(fov_y) / 2.0) / max(1, viewport_height)
        right, up, _ = self.basis()
        self.target = self.target - right * dx * per_pixel + up * dy * per_pixel

    def spec(self, base: CameraSpec) -> CameraSpec:
        """``base`` with this orbit's position and target (what the renderer frames)."""
        return replace(base, position=tuple(float(v) for v in self.position()),
                       target=tuple(float(v) for v in self.target))


def view_yaw(view: str) -> float:
    """The orbit yaw of a named view (front, left, right, back)."""
    d = VIEW_DIRECTIONS[view]
    return math.atan2(d[0], d[2])


def light_angles(vector) -> tuple[float, float]:
    """(azimuth, elevation) in degrees of a direction: azimuth 0 along +Z, +90 along +X; elevation toward +Y."""
    v = np.asarray(vector, np.float64)
    n = float(np.linalg.norm(v)) or 1.0
    v = v / n
    return math.degrees(math.atan2(v[0], v[2])), math.degrees(math.asin(max(-1.0, min(1.0, float(v[1])))))


def light_vector(azimuth: float, elevation: float, length: float = 1.0) -> tuple[float, float, float]:
    """The inverse of :func:`light_angles`, scaled to ``length``."""
    az, el = math.radians(azimuth), math.radians(max(-89.9, min(89.9, elevation)))
    return (length * math.sin(az) * math.cos(el), length * math.sin(el), length * math.cos(az) * math.cos(el))


def drag_light(vector, dx: float, dy: float) -> tuple[float, float, float]:
    """The light direction after a mouse drag of (dx, dy) pixels: right moves it right, up moves it up."""
    az, el = light_angles(vector)
    az = (az + dx * LIGHT_SPEED + 180.0) % 360.0 - 180.0
    return light_vector(az, el - dy * LIGHT_SPEED, float(np.linalg.norm(vector)))
