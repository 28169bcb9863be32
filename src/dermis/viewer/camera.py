"""The viewer's mouse on the orbit camera and the key light (numpy only, no GL, no window); the angles'
convention and the orbit itself are dermis.scene.orbit's."""

from __future__ import annotations

import math

import numpy as np

from ..scene import orbit as _orbit
from ..scene.camera import VIEW_DIRECTIONS
from ..scene.orbit import angles as light_angles
from ..scene.orbit import light_vector

__all__ = ["Orbit", "drag_light", "light_angles", "light_vector", "view_yaw", "VIEW_ORDER"]

ORBIT_SPEED = 0.01  # radians per pixel dragged
ZOOM_STEP = 0.9  # distance factor per wheel notch
LIGHT_SPEED = 0.5  # degrees per pixel dragged
VIEW_ORDER = ("front", "left", "right", "back")  # keys 1-4 and the panel's view buttons
assert set(VIEW_ORDER) == set(VIEW_DIRECTIONS)


class Orbit(_orbit.Orbit):
    """The orbit camera driven by the mouse: drags in pixels, the wheel in notches."""

    def rotate(self, dx: float, dy: float) -> None:
        """Orbit by a mouse drag of (dx, dy) pixels: right turns the head to the right, down looks from above."""
        self.turn(-dx * ORBIT_SPEED, dy * ORBIT_SPEED)

    def zoom(self, notches: float) -> None:
        """Move closer (positive notches, wheel up) or farther."""
        self.distance = max(self.min_distance, min(self.max_distance, self.distance * ZOOM_STEP ** notches))

    def pan(self, dx: float, dy: float, viewport_height: int, fov_y: float) -> None:
        """Slide the target so the head follows the mouse by (dx, dy) pixels."""
        per_pixel = 2.0 * self.distance * math.tan(math.radians(fov_y) / 2.0) / max(1, viewport_height)
        right, up, _ = self.basis()
        self.target = self.target - right * dx * per_pixel + up * dy * per_pixel


def view_yaw(view: str) -> float:
    """The orbit yaw of a named view (front, left, right, back)."""
    d = VIEW_DIRECTIONS[view]
    return math.atan2(d[0], d[2])


def drag_light(vector, dx: float, dy: float) -> tuple[float, float, float]:
    """The light direction after a mouse drag of (dx, dy) pixels: right moves it right, up moves it up."""
    az, el = light_angles(vector)
    az = (az + dx * LIGHT_SPEED + 180.0) % 360.0 - 180.0
    return light_vector(az, el - dy * LIGHT_SPEED, float(np.linalg.norm(vector)))
