"""The canonical scenes' shapes, built in code: a ball and a wedge-shaped plate of skin, and the plain scene
around a shape (a uniform colour map of the measured skin's own albedo, so the path tracer's medium is
that skin itself; for thin shapes, ear and nose masks of 1)."""

from __future__ import annotations

import numpy as np

from ..scene.maps import MapImage
from ..scene.mesh import Mesh
from ..scene.tangents import compute_tangents

SPHERE_RADIUS_M = 0.03
SLAB_SIZE_M = 0.06
SLAB_THICKNESS_M = (0.001, 0.005)  # at the left (-x) and right (+x) edges


def _mesh(positions, normals, uvs, indices, name: str) -> Mesh:
    positions = np.asarray(positions, np.float32)
    normals = np.asarray(normals, np.float32)
    uvs = np.asarray(uvs, np.float32)
    indices = np.asarray(indices, np.uint32)
    tangents = compute_tangents(positions, normals, uvs, indices)
    return Mesh(positions, normals, uvs, indices, tangents, name)


def sphere_mesh(radius: float = SPHERE_RADIUS_M, columns: int = 96, rows: int = 48) -> Mesh:
    """A UV sphere centred at the origin; u runs round +Y (seam at the back), v from the top pole down."""
    u = np.linspace(0.0, 1.0, columns + 1)
    v = np.linspace(0.0, 1.0, rows + 1)
    uu, vv = np.meshgrid(u, v)  # rows: v
    theta, phi = np.pi * vv, 2.0 * np.pi * (uu - 0.5)
    normals = np.stack([np.sin(theta) * np.sin(phi), np.cos(theta), np.sin(theta) * np.cos(phi)], -1).reshape(-1, 3)
    uvs = np.stack([uu, vv], -1).reshape(-1, 2)
    idx = np.arange((rows + 1) * (columns + 1)).reshape(rows + 1, columns + 1)
    a, b, c, d = idx[:-1, :-1], idx[:-1, 1:], idx[1:, :-1], idx[1:, 1:]
    # counter-clockwise seen from outside: normals out
    tris = np.concatenate([np.stack([a, c, b], -1).reshape(-1, 3), np.stack([b, c, d], -1).reshape(-1, 3)])
    p = normals * radius
    area = np.linalg.norm(np.cross(p[tris[:, 1]] - p[tris[:, 0]], p[tris[:, 2]] - p[tris[:, 0]]), axis=1)
    return _mesh(p, normals, uvs, tris[area > 1e-14], "skin sphere")


def slab_mesh(size: float = SLAB_SIZE_M, thickness=SLAB_THICKNESS_M, height: float | None = None) -> Mesh:
    """A plate facing +Z, ``size`` wide and ``height`` tall (default: square), its front at z = 0; its
    thickness runs linearly from left to right.

    Flat-shaded: every face has its own four vertices and its own rectangle of the texture (front
    and back side by side in the top half, the four edges as strips below), so the texture-space
    pipeline lights each face in texels of its own.
    """
    h, v = size / 2.0, (size if height is None else height) / 2.0
    t0, t1 = thickness
    # corners: front face z = 0, back face z = -thickness(x)
    def corner(x, y, back):
        z = -(t0 if x < 0 else t1) if back else 0.0
        return (x, y, z)

    faces = [  # each as four corners counter-clockwise seen from outside: (x, y, back)
        [(-h, -v, 0), (h, -v, 0), (h, v, 0), (-h, v, 0)],  # front
        [(h, -v, 1), (-h, -v, 1), (-h, v, 1), (h, v, 1)],  # back
        [(-h, -v, 1), (-h, -v, 0), (-h, v, 0), (-h, v, 1)],  # left
        [(h, -v, 0), (h, -v, 1), (h, v, 1), (h, v, 0)],  # right
        [(-h, v, 0), (h, v, 0), (h, v, 1), (-h, v, 1)],  # top
        [(-h, -v, 1), (h, -v, 1), (h, -v, 0), (-h, -v, 0)],  # bottom
    ]
    islands = [  # u0, v0, u1, v1 of each face (v = 0 at the top of the image)
        (0.02, 0.02, 0.48, 0.48), (0.52, 0.02, 0.98, 0.48), (0.02, 0.52, 0.48, 0.60),
        (0.52, 0.52, 0.98, 0.60), (0.02, 0.64, 0.48, 0.72), (0.52, 0.64, 0.98, 0.72),
    ]
    positions, normals, uvs, tris = [], [], [], []
    for quad, (u0, v0, u1, v1) in zip(faces, islands):
        p = np.array([corner(*c) for c in quad], np.float64)
        n = np.cross(p[1] - p[0], p[3] - p[0])
        n /= np.linalg.norm(n)
        base = len(positions)
        positions += list(p)
        normals += [n] * 4
        uvs += [(u0, v1), (u1, v1), (u1, v0), (u0, v0)]
        tris += [(base, base + 1, base + 2), (base, base + 2, base + 3)]
    return _mesh(positions, normals, uvs, tris, "skin slab")


def _uniform_map(kind: str, value, channels: int, source: str | None = None) -> MapImage:
    data = np.ascontiguousarray(np.broadcast_to(np.asarray(value, np.float32), (4, 4, channels)))
    return MapImage(kind, data, "linear", source or f"uniform {value:g}")


def simple_scene(mesh: Mesh, label: str, thin: bool):
    from ..optics.medium import DEFAULT_SKIN
    from ..params import Params
    from ..scene.camera import CameraSpec
    from ..scene.scene import Scene

    albedo = DEFAULT_SKIN.realtime_albedo
    maps = {"color": _uniform_map("color", albedo, 3, f"uniform: {DEFAULT_SKIN.name}'s albedo "
                                                      f"{', '.join(f'{v:.3f}' for v in albedo)}")}
    if thin:  # Eq. 3-4 glow wherever the masks say; the whole slab is as thin as an ear
        maps["ear-mask"] = _uniform_map("ear-mask", 1.0, 1)
        maps["nose-mask"] = _uniform_map("nose-mask", 1.0, 1)
    return Scene(mesh=mesh, maps=maps, camera=CameraSpec(), units_per_meter=1.0, params=Params(), source=label)
