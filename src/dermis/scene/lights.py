"""Lights: directional and point, in world space, plus the named rigs."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import DermisError

MAX_LIGHTS = 4  # lights the shader sums (the Frame uniform block's array)
LIGHT_TYPES = ("directional", "point")
LIGHT_SPACES = ("world", "camera")


@dataclass(frozen=True)
class Light:
    """A light. ``vector`` is the direction *toward* the light (directional) or its position (point).

    ``intensity`` is the irradiance at normal incidence for a directional light, and the
    radiant intensity (irradiance at one metre) for a point light, in linear units.
    ``space="camera"`` reads the vector in the camera's frame (x right, y up, z toward the
    viewer), so a rig follows the view; point positions are then relative to the target.
    """

    type: str
    vector: tuple[float, float, float]
    color: tuple[float, float, float] = (1.0, 1.0, 1.0)
    intensity: float = 1.0
    shadows: bool = True
    space: str = "world"

    def __post_init__(self):
        if self.type not in LIGHT_TYPES:
            raise DermisError(f"light type '{self.type}' is not one of {', '.join(LIGHT_TYPES)}")
        if self.space not in LIGHT_SPACES:
            raise DermisError(f"light space '{self.space}' is not one of {', '.join(LIGHT_SPACES)}")
        if not np.isfinite(self.vector).all() or not np.isfinite(self.color).all() or not np.isfinite(self.intensity):
            raise DermisError("a light has a NaN or infinite value; check the scene's [[lights]]")
        if max(abs(v) for v in self.vector) > 1e9 or max(self.color) > 1e6 or self.intensity > 1e6:
            raise DermisError("a light's vector must lie within ±1e9 units, its colour and intensity at most 1e6")
        if self.type == "directional" and np.linalg.norm(self.vector) == 0:
            raise DermisError("a directional light needs a non-zero direction")
        if self.intensity < 0 or min(self.color) < 0:
            raise DermisError("light colour and intensity must not be negative")


def _unit(v) -> tuple[float, float, float]:
    v = np.asarray(v, np.float64)
    return tuple(float(x) for x in v / np.linalg.norm(v))


# Rigs in camera space (x right, y up, z toward the viewer), so each reads the same from every view.
# Three-point lighting [Birn 2000], the paper's indoor example: a warm key above and to the side, a dim
# cool fill opposite, and a back light for the rim.
def _camera_light(vector, color, intensity, shadows=True) -> Light:
    return Light("directional", _unit(vector), color, intensity, shadows, space="camera")


LIGHT_RIGS: dict[str, tuple[Light, ...]] = {
    "three-point": (
        _camera_light((0.65, 0.45, 0.75), (1.0, 0.93, 0.85), 2.0),
        _camera_light((-0.8, 0.05, 0.55), (0.75, 0.85, 1.0), 0.5, shadows=False),
        _camera_light((-0.35, 0.45, -0.85), (1.0, 0.97, 0.92), 1.2),
    ),
    "outdoor": (
        _camera_light((0.3, 0.9, 0.35), (1.0, 0.96, 0.9), 1.2),
        _camera_light((0.0, -0.8, 0.6), (0.45, 0.42, 0.38), 0.25, shadows=False),
    ),
    "front": (_camera_light((0.0, 0.0, 1.0), (1.0, 1.0, 1.0), 2.5),),
    "backlit": (_camera_light((0.05, 0.15, -1.0), (1.0, 0.95, 0.9), 4.0),),
}
