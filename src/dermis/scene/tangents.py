"""Per-vertex tangents in the MikkTSpace convention.

Normal-map bakers (Blender, Substance, xNormal) bake against MikkTSpace, so the
renderer must rebuild the same basis: per-triangle tangents from the UV
derivatives, accumulated per vertex weighted by the corner angle, made
orthogonal to the vertex normal (Gram-Schmidt), with the handedness in w; the
fragment shader rebuilds the bitangent as ``w * cross(N, T)`` without
normalising the interpolated basis. (The reference library also splits
vertices whose tangent frames disagree; loaders already split at UV seams, which
is where that happens on scans, so we do not.)

The tangent-space +Y (a normal map's green channel) follows the OpenGL
convention: it points toward the *top* of the texture image, i.e. toward
decreasing internal v (dermis stores v with the origin at the top-left).
"""

from __future__ import annotations

import numpy as np


def _normalize(v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    length = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.maximum(length, 1e-20), length[..., 0]


def compute_tangents(positions, normals, uvs, indices) -> np.ndarray:
    """Return (N, 4) float32 tangents: xyz unit tangent, w = +1 or -1 handedness."""
    p = np.asarray(positions, np.float64)
    n = np.asarray(normals, np.float64)
    uv = np.asarray(uvs, np.float64).copy()
    uv[:, 1] = 1.0 - uv[:, 1]  # to OpenGL's bottom-left v, MikkTSpace's convention
    tri = np.asarray(indices, np.int64)

    p0, p1, p2 = p[tri[:, 0]], p[tri[:, 1]], p[tri[:, 2]]
    t0, t1, t2 = uv[tri[:, 0]], uv[tri[:, 1]], uv[tri[:, 2]]
    e1, e2 = p1 - p0, p2 - p0
    d1, d2 = t1 - t0, t2 - t0
    det = d1[:, 0] * d2[:, 1] - d2[:, 0] * d1[:, 1]
    ok = np.abs(det) > 1e-20
    r = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)[:, None]
    face_t = (e1 * d2[:, 1:2] - e2 * d1[:, 1:2]) * r
    face_b = (e2 * d1[:, 0:1] - e1 * d2[:, 0:1]) * r
    face_t, _ = _normalize(face_t)
    face_b, _ = _normalize(face_b)

    tangent = np.zeros_like(p)
    bitangent = np.zeros_like(p)
    corners = (p0, p1, p2)
    for k in range(3):  # weight each corner by its angle, as MikkTSpace does
        a = _normalize(corners[(k + 1) % 3] - corners[k])[0]
        b = _normalize(corners[(k + 2) % 3] - corners[k])[0]
        angle = np.arccos(np.clip((a * b).sum(axis=1), -1.0, 1.0))[:, None]
        np.add.at(tangent, tri[:, k], face_t * angle)
        np.add.at(bitangent, tri[:, k], face_b * angle)

    # Gram-Schmidt against the normal; vertices with no usable UV get any perpendicular.
    tangent -= n * (n * tangent).sum(axis=1, keepdims=True)
    tangent, length = _normalize(tangent)
    missing = length < 1e-12
    if missing.any():
        helper = np.where(np.abs(n[missing, 0:1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
        fallback = np.cross(n[missing], helper)
        tangent[missing] = _normalize(fallback)[0]
    handedness = np.where((np.cross(n, tangent) * bitangent).sum(axis=1) < 0.0, -1.0, 1.0)
    return np.concatenate([tangent, handedness[:, None]], axis=1).astype(np.float32)
