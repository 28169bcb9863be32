"""Mesh bakes in UV space: rasterisation, dilation, ambient occlusion, thickness, translucency masks."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from dermis.bake.ao import bake_ao
from dermis.bake.masks import bake_masks
from dermis.bake.thickness import CONE_HALF_ANGLE_DEG, bake_thickness
from dermis.bake.uv_raster import dilate, rasterize_uv
from dermis.scene.mesh import Mesh

ASSETS = Path(__file__).resolve().parents[1].parent / "shared" / "assets" / "lee-perry-smith"
LPS_UNITS_PER_METER = 19.861


def make_mesh(positions, uvs, indices, normals=None) -> Mesh:
    positions = np.asarray(positions, np.float32)
    indices = np.asarray(indices, np.uint32)
    if normals is None:  # flat-ish: area-weighted vertex normals
        tri = positions[indices.astype(np.int64)]
        face = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        normals = np.zeros_like(positions)
        for k in range(3):
            np.add.at(normals, indices[:, k], face)
    normals = np.asarray(normals, np.float32)
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    tangents = np.tile(np.array([1, 0, 0, 1], np.float32), (len(positions), 1))
    return Mesh(positions, normals, np.asarray(uvs, np.float32), indices, tangents)


def affine(uv):
    """The test quad's surface: positions linear in uv."""
    u, v = uv[..., 0], uv[..., 1]
    return np.stack([2.0 * u + 1.0, 3.0 * v - 1.0, 0.5 * u - v], axis=-1)


def quad_mesh(u0, v0, u1, v1):
    uvs = np.array([[u0, v0], [u1, v0], [u1, v1], [u0, v1]])
    return make_mesh(affine(uvs), uvs, [[0, 1, 2], [0, 2, 3]])


def texel_centres(size):
    c = (np.arange(size) + 0.5) / size
    u, v = np.meshgrid(c, c)  # u along columns, v along rows (top-left origin)
    return np.stack([u, v], axis=-1)


def uv_sphere(radius=1.0, columns=48, rows=24):
    """A lat-long sphere with spherical UVs (seam column duplicated; poles as rows of copies)."""
    u = np.linspace(0.0, 1.0, columns + 1)
    v = np.linspace(0.0, 1.0, rows + 1)
    uu, vv = np.meshgrid(u, v)
    theta, phi = vv * np.pi, uu * 2.0 * np.pi
    n = np.stack([np.sin(theta) * np.cos(phi), np.cos(theta), -np.sin(theta) * np.sin(phi)], axis=-1).reshape(-1, 3)
    w = columns + 1
    quads = [(r * w + c, r * w + c + 1, (r + 1) * w + c + 1, (r + 1) * w + c) for r in range(rows) for c in range(columns)]
    tris = []
    for a, b, c, d in quads:
        tris += [(a, d, c), (a, c, b)]
    tris = np.array(tris)
    p = radius * n
    area = np.linalg.norm(np.cross(p[tris[:, 1]] - p[tris[:, 0]], p[tris[:, 2]] - p[tris[:, 0]]), axis=1)
    return make_mesh(p, np.stack([uu, vv], -1).reshape(-1, 2), tris[area > 1e-9], normals=n)


# The trough: a U-shaped channel (floor 1 wide, walls 3 high) with flat rims outward, 20 long.
TROUGH_PROFILE = np.array([[-2.5, 3.0], [-0.5, 3.0], [-0.5, 0.0], [0.5, 0.0], [0.5, 3.0], [2.5, 3.0]])
TROUGH_LENGTH = 20.0
TROUGH_UV_PAD = 0.1  # the island spans [0.1, 0.9] in u and v


def trough_mesh(segments_along=20):
    """The U profile swept along z, every profile segment with its own vertices (flat normals).

    u runs along the profile by arc length, v along the channel; the normals face
    into the U (up on the floor and rims).
    """
    lengths = np.linalg.norm(np.diff(TROUGH_PROFILE, axis=0), axis=1)
    arc = np.concatenate([[0.0], np.cumsum(lengths)]) / lengths.sum()
    zs = np.linspace(-TROUGH_LENGTH / 2, TROUGH_LENGTH / 2, segments_along + 1)
    positions, uvs, normals, tris = [], [], [], []
    for s in range(len(TROUGH_PROFILE) - 1):
        (x0, y0), (x1, y1) = TROUGH_PROFILE[s], TROUGH_PROFILE[s + 1]
        dx, dy = x1 - x0, y1 - y0
        inward = np.array([-dy, dx, 0.0]) / np.hypot(dx, dy)  # left of the walking direction: into the U
        first = len(positions)
        for k, z in enumerate(zs):
            t = k / segments_along
            for x, y, a in ((x0, y0, arc[s]), (x1, y1, arc[s + 1])):
                positions.append((x, y, z))
                uvs.append((TROUGH_UV_PAD + a * (1 - 2 * TROUGH_UV_PAD), TROUGH_UV_PAD + t * (1 - 2 * TROUGH_UV_PAD)))
                normals.append(inward)
        for k in range(segments_along):
            a, b = first + 2 * k, first + 2 * k + 1
            c, d = a + 2, b + 2
            tris += [(a, b, d), (a, d, c)]
    return make_mesh(positions, uvs, tris, normals=normals), arc


def trough_region(arc, segment, size, margin=0.2):
    """Texel mask of the middle part of one profile segment, away from the channel's ends."""
    uv = texel_centres(size)
    u = (uv[..., 0] - TROUGH_UV_PAD) / (1 - 2 * TROUGH_UV_PAD)
    v = (uv[..., 1] - TROUGH_UV_PAD) / (1 - 2 * TROUGH_UV_PAD)
    a, b = arc[segment], arc[segment + 1]
    pad = margin * (b - a)
    return (u > a + pad) & (u < b - pad) & (v > 0.3) & (v < 0.7)


def box_mesh(sx, sy, sz):
    """A closed box centred at the origin, each face its own UV island in a 3 x 2 atlas."""
    half = np.array([sx, sy, sz]) / 2.0
    positions, uvs, normals, tris = [], [], [], []
    for face, (axis, sign) in enumerate([(a, s) for a in range(3) for s in (1.0, -1.0)]):
        n = np.zeros(3)
        n[axis] = sign
        e1 = np.zeros(3)
        e1[(axis + 1) % 3] = 1.0
        e2 = np.cross(n, e1)
        cu, cv = (face % 3) / 3.0, (face // 3) / 2.0
        first = len(positions)
        for i, j in ((0, 0), (1, 0), (1, 1), (0, 1)):
            p = n * half + (2 * i - 1) * e1 * half + (2 * j - 1) * e2 * half
            positions.append(p)
            uvs.append((cu + (0.02 + 0.96 * i) / 3.0, cv + (0.02 + 0.96 * j) / 2.0))
            normals.append(n)
        tris += [(first, first + 1, first + 2), (first, first + 2, first + 3)]
    return make_mesh(positions, uvs, tris, normals=normals)


# --- rasterisation ---


def test_rasterize_quad_covers_its_uv_rectangle_and_interpolates_linearly():
    size = 64
    u0, v0, u1, v1 = 0.13, 0.21, 0.71, 0.58
    surface = rasterize_uv(quad_mesh(u0, v0, u1, v1), size)
    uv = texel_centres(size)
    inside = (uv[..., 0] >= u0) & (uv[..., 0] <= u1) & (uv[..., 1] >= v0) & (uv[..., 1] <= v1)
    np.testing.assert_array_equal(surface.mask, inside)  # no holes along the shared diagonal either
    assert abs(surface.mask.sum() / size**2 - (u1 - u0) * (v1 - v0)) < 0.01
    np.testing.assert_allclose(surface.positions[surface.mask], affine(uv[surface.mask]), atol=1e-5)
    assert set(np.unique(surface.triangle[surface.mask])) == {0, 1}
    assert (surface.triangle[~surface.mask] == -1).all()
    assert (surface.positions[~surface.mask] == 0).all()
    np.testing.assert_allclose(np.linalg.norm(surface.normals[surface.mask], axis=-1), 1.0, atol=1e-5)


def test_rasterize_tilted_triangle_area_and_normals():
    size = 128
    uvs = np.array([[0.1, 0.2], [0.9, 0.35], [0.3, 0.95]])
    normals = np.array([[0, 0, 1], [1, 0, 0], [0, 1, 0]], np.float32)
    mesh = make_mesh(affine(uvs), uvs, [[0, 1, 2]], normals=normals)
    surface = rasterize_uv(mesh, size)
    (ax, ay), (bx, by) = uvs[1] - uvs[0], uvs[2] - uvs[0]
    area = 0.5 * abs(ax * by - ay * bx)
    assert abs(surface.mask.sum() / size**2 - area) / area < 0.02
    n = surface.normals[surface.mask]
    np.testing.assert_allclose(np.linalg.norm(n, axis=-1), 1.0, atol=1e-5)
    # interpolated, not flat: the texel nearest each corner leans toward that corner's normal
    uv = texel_centres(size)[surface.mask]
    for corner, normal in zip(uvs, normals):
        nearest = np.argmin(np.linalg.norm(uv - corner, axis=1))
        assert n[nearest] @ normal > 0.9


# --- dilation ---


def test_dilate_fills_border_texels_with_nearest_and_keeps_covered():
    mask = np.zeros((16, 16), bool)
    mask[4:8, 4:8] = True
    image = np.zeros((16, 16, 3), np.float32)
    image[mask] = np.arange(48, dtype=np.float32).reshape(16, 3) + 1.0
    out = dilate(image, mask, 2)
    np.testing.assert_array_equal(out[mask], image[mask])
    np.testing.assert_array_equal(out[4, 2], image[4, 4])  # two to the left of a covered texel
    np.testing.assert_array_equal(out[9, 7], image[7, 7])  # two below
    np.testing.assert_array_equal(out[4, 1], 0.0)  # three away: beyond reach
    np.testing.assert_array_equal(out[0, 0], 0.0)
    grey = dilate(image[..., 0], mask, 2)
    assert grey.shape == (16, 16) and grey[2, 5] == image[4, 5, 0]


def test_bake_is_dilated_past_island_borders():
    mesh, arc = trough_mesh()
    size = 32  # the island starts at v = 0.1: rows 0-2 are background, row 3 the first covered
    surface = rasterize_uv(mesh, size)
    assert not surface.mask[:3].any() and surface.mask[3].any()
    ao = bake_ao(mesh, size=size, rays=16, dilation=2)
    floor = np.flatnonzero(trough_region(arc, 2, size, margin=0.0).any(axis=0))
    assert len(floor) >= 2 and (ao[3, floor] < 0.9).all()  # the dark floor, at the island's top edge
    np.testing.assert_array_equal(ao[1, floor], ao[3, floor])  # carried out two texels
    np.testing.assert_array_equal(ao[2, floor], ao[3, floor])
    assert (ao[0] == 1.0).all()  # three out: beyond the dilation, the neutral background


# --- ambient occlusion ---


@pytest.mark.parametrize("columns, rows", [(48, 24), (12, 6)])
def test_ao_of_a_convex_sphere_is_about_one(columns, rows):
    mesh = uv_sphere(columns=columns, rows=rows)
    surface = rasterize_uv(mesh, 64)
    ao = bake_ao(mesh, size=64, rays=32)
    assert ao.dtype == np.float32 and ao.shape == (64, 64)
    assert ao[surface.mask].mean() > 0.97
    # Not one ray may be lost, not even on the coarse facets where the smooth normals'
    # hemispheres dip below the flat triangles.
    assert ao[surface.mask].min() > 0.99


def test_ao_trough_floor_is_dark_and_rims_bright():
    mesh, arc = trough_mesh()
    size = 96
    surface = rasterize_uv(mesh, size)
    ao = bake_ao(mesh, size=size, rays=32)
    floor = ao[trough_region(arc, 2, size) & surface.mask]
    rims = ao[(trough_region(arc, 0, size) | trough_region(arc, 4, size)) & surface.mask]
    walls = ao[(trough_region(arc, 1, size) | trough_region(arc, 3, size)) & surface.mask]
    assert len(floor) > 20 and len(rims) > 20
    assert floor.mean() < 0.4
    # an infinitely long slot 1 wide and 3 deep lets sin(atan(0.5 / 3)) = 0.16 of the cosine-weighted sky in
    assert 0.1 < floor.mean() < 0.3
    assert rims.mean() > 0.8 and rims.mean() > floor.mean() + 0.4
    assert walls.mean() < rims.mean() - 0.4  # facing the other wall


def test_ao_is_deterministic_per_seed_and_reports_progress():
    mesh, _ = trough_mesh()
    calls = []
    a = bake_ao(mesh, size=48, rays=16, seed=3, progress=calls.append)
    b = bake_ao(mesh, size=48, rays=16, seed=3)
    c = bake_ao(mesh, size=48, rays=16, seed=4)
    np.testing.assert_array_equal(a, b)
    assert np.abs(a - c).max() > 0.05
    assert calls and calls[-1] == 1.0 and all(x <= y for x, y in zip(calls, calls[1:]))


# --- thickness ---


def test_thickness_of_a_slab_in_mesh_units():
    thick = 0.1
    mesh = box_mesh(4.0, 4.0, thick)
    size = 96
    surface = rasterize_uv(mesh, size)
    t = bake_thickness(mesh, size=size, rays=16)
    uv = texel_centres(size)
    # face 4 is +Z (the slab's top), atlas cell (1, 1): its middle, away from the slab's edges
    middle = (np.abs(uv[..., 0] - 1.5 / 3) < 0.1) & (np.abs(uv[..., 1] - 0.75) < 0.15) & surface.mask
    cos_max = np.cos(np.radians(CONE_HALF_ANGLE_DEG))
    mean_path = thick * -np.log(cos_max) / (1.0 - cos_max)  # mean 1/cos over a uniform cone
    assert abs(t[middle].mean() - mean_path) / mean_path < 0.03
    # the box's side faces (4 thick in x or y, their rays mostly go across the slab's 0.1)
    assert t[surface.mask].max() < 5.0
    a = bake_thickness(mesh, size=32, rays=8, seed=1)
    np.testing.assert_array_equal(a, bake_thickness(mesh, size=32, rays=8, seed=1))


def test_thickness_counts_misses_as_the_diagonal():
    mesh, _ = trough_mesh()  # open: rays into the floor leave through the underside, into nothing
    size = 32
    surface = rasterize_uv(mesh, size)
    t = bake_thickness(mesh, size=size, rays=8)
    diagonal = float(np.linalg.norm(mesh.positions.max(0) - mesh.positions.min(0)))
    floor = trough_region(trough_mesh()[1], 2, size) & surface.mask
    np.testing.assert_allclose(t[floor], diagonal, rtol=1e-5)


# --- translucency masks ---


def _sample(image, uv, radius=1):
    """Texel values around a uv (top-left origin): the (2r+1)^2 neighbourhood."""
    size = image.shape[0]
    row, col = int(uv[1] * size), int(uv[0] * size)
    return image[max(0, row - radius) : row + radius + 1, max(0, col - radius) : col + radius + 1]


def _head_points(mesh, units_per_meter):
    """Vertex indices of the nose tip, the two ears (at eye height) and the forehead, found by geometry."""
    p = mesh.positions / units_per_meter  # metres
    top = p[:, 1].max()
    cranium = p[(p[:, 1] > top - 0.09) & (p[:, 1] < top - 0.04)]
    cx = 0.5 * (cranium[:, 0].min() + cranium[:, 0].max())
    head = (p[:, 1] > top - 0.25) & (p[:, 1] < top - 0.08) & (np.abs(p[:, 0] - cx) < 0.02)
    nose = np.flatnonzero(head)[np.argmax(p[head, 2])]
    eyes = (p[:, 1] > p[nose, 1] + 0.02) & (p[:, 1] < p[nose, 1] + 0.045)
    left = np.flatnonzero(eyes)[np.argmin(p[eyes, 0])]
    right = np.flatnonzero(eyes)[np.argmax(p[eyes, 0])]
    brow = (p[:, 1] > top - 0.07) & (p[:, 1] < top - 0.04) & (np.abs(p[:, 0] - cx) < 0.015)
    forehead = np.flatnonzero(brow)[np.argmax(p[brow, 2])]
    return {"nose": nose, "left ear": left, "right ear": right, "forehead": forehead}


@pytest.fixture(scope="module")
def lee_perry_smith():
    path = ASSETS / "LeePerrySmith.glb"
    if not path.is_file():
        pytest.skip(f"{path} is absent")
    from dermis.scene.loaders import load_mesh

    mesh, _ = load_mesh(path, "bottom-left")
    return mesh, bake_masks(mesh, LPS_UNITS_PER_METER, size=256, rays=16)


def test_real_head_masks_find_the_ears_and_the_nose(lee_perry_smith):
    mesh, masks = lee_perry_smith
    ear, nose = masks["ear-mask"], masks["nose-mask"]
    for m in (ear, nose):
        assert m.shape == (256, 256) and m.dtype == np.float32 and m.min() >= 0.0 and m.max() <= 1.0
    points = _head_points(mesh, LPS_UNITS_PER_METER)
    uv = mesh.uvs[list(points.values())]
    at = dict(zip(points, uv))
    for side in ("left ear", "right ear"):
        assert _sample(ear, at[side]).max() > 0.6, side
        assert _sample(nose, at[side]).max() < 0.05, side
    assert _sample(nose, at["nose"]).max() > 0.6
    assert _sample(ear, at["nose"]).max() < 0.05
    assert _sample(ear, at["forehead"], 2).max() < 0.05
    assert _sample(nose, at["forehead"], 2).max() < 0.05
    # the masks are local: most of the bust is neither ear nor nose
    assert (ear > 0.2).mean() < 0.03 and (nose > 0.2).mean() < 0.03


def test_real_head_masks_are_smooth(lee_perry_smith):
    _, masks = lee_perry_smith
    for name, m in masks.items():
        step = max(np.abs(np.diff(m, axis=0)).max(), np.abs(np.diff(m, axis=1)).max())
        assert step < 0.6, name  # blurred: no jump from 0 to 1 between neighbouring texels


def test_default_head_masks_agree_with_the_painted_ones():
    from dermis.scene.default_head import HEAD_V_EXTENT, build_default_head

    mesh, maps = build_default_head(texture_size=128)
    size = 128
    masks = bake_masks(mesh, 1.0, size=size, rays=16)
    painted_ear = maps["ear-mask"].data[..., 0] / 255.0
    painted_nose = maps["nose-mask"].data[..., 0] / 255.0
    surface = rasterize_uv(mesh, size)
    ear, nose = masks["ear-mask"], masks["nose-mask"]
    assert ear[(painted_ear > 0.6) & surface.mask].mean() > 0.7
    assert nose[(painted_nose > 0.5) & surface.mask].mean() > 0.5
    head_island = surface.mask.copy()
    head_island[int(HEAD_V_EXTENT * size) :] = False
    neither = head_island & (painted_nose < 0.02)
    assert np.percentile(nose[neither], 99) < 0.05
    assert np.percentile(ear[neither], 97) < 0.05  # (head skin hidden inside the ear shells is thin too)
    points = _head_points(mesh, 1.0)
    assert _sample(nose, mesh.uvs[points["nose"]]).max() > 0.6
    assert _sample(ear, mesh.uvs[points["forehead"]], 2).max() < 0.05
