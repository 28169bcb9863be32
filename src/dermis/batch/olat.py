"""One light at a time (OLAT), as a light stage captures a face: the head lit by each light of a layout
alone, no environment, so any lighting can be made after as a weighted sum of the frames.

The layout is a Fibonacci sphere: ``count`` directions spread evenly over the whole sphere around the
head (each stands for 4 pi / count of solid angle), in world space, fixed to the head rather than the
camera. :func:`environment_weights` gives the weight of each frame that relights the head with an
environment: its radiance integrated over each light's cell of the sphere (the cube texels nearest to
that light's direction).
"""

from __future__ import annotations

import math

import numpy as np

from ..scene.lights import Light

DEFAULT_COUNT = 156  # as many lights as recent light-stage face datasets use (their own layout is not this one)


def fibonacci_directions(count: int) -> np.ndarray:
    """(count, 3) unit vectors toward the lights, evenly spread (the golden-angle spiral), +Y up."""
    k = np.arange(count) + 0.5
    y = 1.0 - 2.0 * k / count
    radius = np.sqrt(np.maximum(1.0 - y * y, 0.0))
    angle = math.pi * (3.0 - math.sqrt(5.0)) * k
    return np.stack([radius * np.sin(angle), y, radius * np.cos(angle)], axis=1)


def olat_light(direction, color=(1.0, 1.0, 1.0), intensity: float = 1.0) -> Light:
    """The one light of a frame: directional, in world space, casting shadows."""
    return Light("directional", tuple(float(v) for v in direction), tuple(color), float(intensity), True, "world")


def black_environment():
    """An environment that gives no light (the frames are lit by their one light alone)."""
    from ..bake.environment import EnvironmentCubes

    zeros = np.zeros((6, 4, 4, 3), np.float32)
    return EnvironmentCubes(zeros, zeros, np.zeros((9, 3), np.float32), "none (OLAT)", ())


def environment_weights(radiance_faces: np.ndarray, directions: np.ndarray) -> np.ndarray:
    """(count, 3) RGB weights: the environment's radiance integrated over each light's cell (its nearest cube
    texels, by their solid angles). A frame lit by a light of intensity 1 (irradiance at normal incidence)
    times its weight is the light that cell of the environment sends."""
    from ..bake.environment import face_directions, texel_solid_angles

    n = radiance_faces.shape[1]
    texels = face_directions(n).reshape(-1, 3)
    solid = np.broadcast_to(texel_solid_angles(n), (6, n, n)).reshape(-1)
    nearest = np.argmax(texels @ np.asarray(directions, np.float64).T, axis=1)
    weights = np.zeros((len(directions), 3))
    np.add.at(weights, nearest, radiance_faces.reshape(-1, 3) * solid[:, None])
    return weights
