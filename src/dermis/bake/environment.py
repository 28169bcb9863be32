"""Environment light as cube maps: the paper's diffuse cube (§3.2) and blurred reflection cube (§4).

A radiance environment (procedural by default) is projected onto 9 spherical
harmonics; the diffuse cube stores the irradiance E(n)/pi it implies [Ramamoorthi &
Hanrahan 2001], so the shader's lookup by the normal-mapped normal gives diffuse
light directly. The reflection cube stores radiance; the renderer mip-maps it and
samples a coarse level for the paper's "blurred environment".

Cube faces follow OpenGL's order and orientation (+X, -X, +Y, -Y, +Z, -Z; table 8.19 of
the GL 4.5 spec); row 0 of a face is its t = 0 edge, as uploaded.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

FACE_NAMES = ("+x", "-x", "+y", "-y", "+z", "-z")


def face_directions(size: int) -> np.ndarray:
    """Unit direction through the centre of every texel: (6, size, size, 3), [face, row t, column s]."""
    c = (np.arange(size) + 0.5) / size * 2.0 - 1.0
    tc, sc = np.meshgrid(c, c, indexing="ij")  # tc varies down the rows, sc along the columns
    one = np.ones_like(sc)
    faces = np.stack([
        np.stack([one, -tc, -sc], -1),    # +X: sc = -z, tc = -y
        np.stack([-one, -tc, sc], -1),    # -X: sc = +z, tc = -y
        np.stack([sc, one, tc], -1),      # +Y: sc = +x, tc = +z
        np.stack([sc, -one, -tc], -1),    # -Y: sc = +x, tc = -z
        np.stack([sc, -tc, one], -1),     # +Z: sc = +x, tc = -y
        np.stack([-sc, -tc, -one], -1),   # -Z: sc = -x, tc = -y
    ])
    return faces / np.linalg.norm(faces, axis=-1, keepdims=True)


def texel_solid_angles(size: int) -> np.ndarray:
    """Solid angle of every texel of one face, (size, size); the six faces sum to 4 pi."""
    edges = np.linspace(-1.0, 1.0, size + 1)
    x, y = np.meshgrid(edges, edges, indexing="ij")
    corner = np.arctan2(x * y, np.sqrt(x * x + y * y + 1.0))  # area element integral
    return corner[1:, 1:] - corner[:-1, 1:] - corner[1:, :-1] + corner[:-1, :-1]


def sh9_basis(d: np.ndarray) -> np.ndarray:
    """Real spherical harmonics up to l = 2 at unit directions d (..., 3) -> (..., 9)."""
    x, y, z = d[..., 0], d[..., 1], d[..., 2]
    return np.stack([
        0.282095 * np.ones_like(x),
        0.488603 * y, 0.488603 * z, 0.488603 * x,
        1.092548 * x * y, 1.092548 * y * z, 0.315392 * (3.0 * z * z - 1.0),
        1.092548 * x * z, 0.546274 * (x * x - y * y),
    ], -1)


# Convolution of radiance with the clamped cosine, per band (Ramamoorthi & Hanrahan 2001).
_COSINE_BANDS = np.array([np.pi, *[2.0 * np.pi / 3.0] * 3, *[np.pi / 4.0] * 5])


def project_sh9(faces: np.ndarray) -> np.ndarray:
    """SH9 coefficients (9, 3) of a radiance cube (6, n, n, 3)."""
    n = faces.shape[1]
    basis = sh9_basis(face_directions(n))  # (6, n, n, 9)
    weights = np.broadcast_to(texel_solid_angles(n), (6, n, n))[..., None]
    return np.einsum("fijk,fijc->kc", basis * weights, faces)


def irradiance_from_sh9(coefficients: np.ndarray, directions: np.ndarray) -> np.ndarray:
    """Diffuse radiance E(n)/pi for unit normals (..., 3): a white Lambertian surface's brightness."""
    return np.maximum(sh9_basis(directions) @ (coefficients * _COSINE_BANDS[:, None]) / np.pi, 0.0)


def procedural_radiance(d: np.ndarray) -> np.ndarray:
    """A studio-like default world: a soft sky above, a warm key area to the front-right, a dim floor.

    Heads face +Z; the environment is brighter above and in front, so the face reads well.
    """
    x, y, z = d[..., 0], d[..., 1], d[..., 2]
    sky = np.array([0.55, 0.62, 0.75]) * (0.5 + 0.5 * np.clip(y, 0, 1))[..., None]
    ground = np.array([0.16, 0.13, 0.11]) * np.clip(-y, 0, 1)[..., None] ** 0.5
    horizon = np.array([0.35, 0.33, 0.31]) * np.exp(-8.0 * y * y)[..., None]
    key_dir = np.array([0.55, 0.45, 0.70]) / np.linalg.norm([0.55, 0.45, 0.70])
    key = np.array([5.0, 4.4, 3.8]) * np.exp(18.0 * ((d @ key_dir) - 1.0))[..., None]
    rim_dir = np.array([-0.4, 0.3, -0.87]) / np.linalg.norm([-0.4, 0.3, -0.87])
    rim = np.array([1.2, 1.3, 1.5]) * np.exp(14.0 * ((d @ rim_dir) - 1.0))[..., None]
    return np.where((y >= 0)[..., None], sky, ground) + horizon + key + rim


@dataclass(frozen=True)
class EnvironmentCubes:
    """What the shader samples: float32 cube faces (6, n, n, 3), linear light."""

    irradiance: np.ndarray  # diffuse: E(n)/pi, looked up by the normal
    radiance: np.ndarray  # reflections: looked up by the reflection vector (mip-mapped on upload)
    sh9: np.ndarray  # (9, 3), kept for tests and bakes
    source: str


def cubes_from_radiance(radiance_faces: np.ndarray, irradiance_size: int = 32, source: str = "") -> EnvironmentCubes:
    sh = project_sh9(radiance_faces)
    irradiance = irradiance_from_sh9(sh, face_directions(irradiance_size)).astype(np.float32)
    return EnvironmentCubes(irradiance, radiance_faces.astype(np.float32), sh, source)


def default_environment(size: int = 64) -> EnvironmentCubes:
    """The procedural default world, so nothing outside dermis is needed."""
    return cubes_from_radiance(procedural_radiance(face_directions(size)), source="procedural studio")
