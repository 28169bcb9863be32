"""The embedded procedural default head: its mesh is sound and its maps put features in place."""

from __future__ import annotations

import numpy as np
import pytest

from dermis.scene import default_head as dh
from dermis.scene.default_head import build_default_head
from dermis.scene.maps import MAP_KINDS

from conftest import SMALL_HEAD_SIZE as SIZE  # the maps the session's small head was built with



def texel(image, uv):
    """The map's values (floats in [0, 1]) at texture coordinates uv (top-left origin)."""
    h, w = image.data.shape[:2]
    col = np.clip((np.asarray(uv)[..., 0] * w).astype(int), 0, w - 1)
    row = np.clip((np.asarray(uv)[..., 1] * h).astype(int), 0, h - 1)
    return image.data[row, col].astype(float) / 255.0


def nearest_vertex(mesh, point, head_only=True):
    d = np.linalg.norm(mesh.positions - np.asarray(point, np.float32), axis=1)
    if head_only:
        d[mesh.uvs[:, 1] > dh.HEAD_V_EXTENT] = np.inf
    return int(np.argmin(d))


def ear_vertices(mesh):
    return mesh.uvs[:, 1] > dh.HEAD_V_EXTENT


# --- the mesh ---


def test_the_same_call_gives_identical_arrays():
    first_mesh, first_maps = build_default_head(64)
    second_mesh, second_maps = build_default_head(64)
    for name in ("positions", "normals", "uvs", "indices", "tangents"):
        assert np.array_equal(getattr(first_mesh, name), getattr(second_mesh, name)), name
    for kind in MAP_KINDS:
        assert np.array_equal(first_maps[kind].data, second_maps[kind].data), kind


def test_about_the_papers_vertex_count(mesh):
    assert 3000 <= mesh.vertex_count <= 4500
    assert mesh.triangle_count > mesh.vertex_count  # a closed-ish surface has ~2 triangles a vertex


def test_arrays_have_the_mesh_contract(mesh):
    n = mesh.vertex_count
    assert mesh.positions.dtype == np.float32 and mesh.positions.shape == (n, 3)
    assert mesh.normals.dtype == np.float32 and mesh.normals.shape == (n, 3)
    assert mesh.uvs.dtype == np.float32 and mesh.uvs.shape == (n, 2)
    assert mesh.tangents.dtype == np.float32 and mesh.tangents.shape == (n, 4)
    assert mesh.indices.dtype == np.uint32 and mesh.indices.shape[1] == 3
    for name in ("positions", "normals", "uvs", "tangents"):
        assert np.isfinite(getattr(mesh, name)).all(), name
    assert int(mesh.indices.max()) < n
    assert set(np.unique(mesh.tangents[:, 3])) <= {-1.0, 1.0}
    used = np.zeros(n, bool)
    used[mesh.indices.ravel()] = True
    assert used.all(), "every vertex belongs to a triangle"


def test_sized_and_oriented_like_a_real_head(mesh):
    p = mesh.positions
    lo, hi = mesh.bounds()
    assert 0.10 < hi[1] < 0.13, "the crown, about 0.115 m above the centre"
    crown = p[np.argmax(p[:, 1])]
    assert abs(crown[0]) < 0.005
    nose_tip = p[np.argmax(p[:, 2])]  # the face looks toward +Z; the nose is its foremost point
    assert abs(nose_tip[0]) < 0.005 and -0.06 < nose_tip[1] < 0.0 and 0.11 < nose_tip[2] < 0.14
    head = p[~ear_vertices(mesh)]
    assert 0.13 < np.ptp(head[:, 0]) < 0.17, "about 0.15 m wide without the ears"
    assert 0.18 < np.ptp(head[:, 2]) < 0.25, "about 0.20 m front to back"
    chin = p[(np.abs(p[:, 0]) < 0.01) & (p[:, 2] > 0.06)][:, 1].min()
    assert 0.21 < hi[1] - chin < 0.25, "about 0.23 m from crown to chin"
    assert lo[1] < chin - 0.04, "a neck below the chin"


def test_normals_are_unit_and_point_outward(mesh):
    assert np.allclose(np.linalg.norm(mesh.normals, axis=1), 1.0, atol=1e-5)
    outward = np.einsum("ij,ij->i", mesh.normals, mesh.positions - mesh.positions.mean(axis=0))
    assert outward.mean() > 0.0
    assert (outward > 0.0).mean() > 0.85


def test_triangles_wind_counter_clockwise_seen_from_outside(mesh):
    p = mesh.positions.astype(np.float64)
    tri = mesh.indices.astype(np.int64)
    face = np.cross(p[tri[:, 1]] - p[tri[:, 0]], p[tri[:, 2]] - p[tri[:, 0]])
    vertex_normal = mesh.normals[tri].sum(axis=1)
    agree = np.einsum("ij,ij->i", face, vertex_normal) > 0.0
    assert agree.mean() > 0.99


def test_surface_has_no_cracks_and_the_neck_is_open_at_the_bottom(mesh):
    # Weld the seam and pole duplicates by position; then every edge is shared by two
    # triangles, except the neck's rim, which lies at its lowest height.
    _, spot = np.unique(np.round(mesh.positions, 6), axis=0, return_inverse=True)
    tri = spot.reshape(-1)[mesh.indices.astype(np.int64)]
    edges = np.sort(np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]]), axis=1)
    edges = edges[edges[:, 0] != edges[:, 1]]
    unique, counts = np.unique(edges, axis=0, return_counts=True)
    assert counts.max() == 2
    border = np.unique(unique[counts == 1])
    assert len(border) > 0, "the neck ends open"
    welded_y = np.zeros(spot.max() + 1)
    welded_y[spot.reshape(-1)] = mesh.positions[:, 1]
    assert np.allclose(welded_y[border], mesh.positions[:, 1].min(), atol=1e-4)


def test_seam_vertices_are_duplicated_with_different_uvs(mesh):
    head = ~ear_vertices(mesh)
    left = head & (mesh.uvs[:, 0] == 0.0) & (mesh.uvs[:, 1] > 0.0)
    right = head & (mesh.uvs[:, 0] == 1.0) & (mesh.uvs[:, 1] > 0.0)
    assert left.sum() == right.sum() > 10
    assert np.array_equal(mesh.positions[left], mesh.positions[right])
    assert (mesh.positions[left][:, 2] < 0.0).all(), "the seam runs down the back of the head"


def test_uvs_fill_the_unit_square_without_overlapping(mesh):
    uv = mesh.uvs.astype(np.float64)
    assert uv.min() >= 0.0 and uv.max() <= 1.0
    tri = mesh.indices.astype(np.int64)
    a, b, c = uv[tri[:, 0]], uv[tri[:, 1]], uv[tri[:, 2]]
    area = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (c[:, 0] - a[:, 0]) * (b[:, 1] - a[:, 1])
    assert (area != 0.0).all()
    assert (np.sign(area) == np.sign(area[0])).all(), "no island is flipped"
    # Count the triangles over random points: islands that overlapped would cover some twice.
    px, py = np.random.default_rng(7).uniform(0.0, 1.0, (2, 1200, 1))
    covered = np.zeros(px.shape[0], int)
    for start in range(0, len(tri), 2000):
        sl = slice(start, start + 2000)
        corners = [(p[sl, 0][None], p[sl, 1][None]) for p in (a, b, c)]

        def side(k):  # > 0 where the point is left of the triangle's edge k -> k + 1
            (x0, y0), (x1, y1) = corners[k], corners[(k + 1) % 3]
            return (x1 - x0) * (py - y0) - (y1 - y0) * (px - x0)

        e0, e1, e2 = side(0), side(1), side(2)
        inside = ((e0 > 0) & (e1 > 0) & (e2 > 0)) | ((e0 < 0) & (e1 < 0) & (e2 < 0))
        covered += inside.sum(axis=1)
    assert covered.max() == 1
    assert (covered == 1).mean() > 0.5, "the islands use most of the texture"


def test_ears_stick_out_as_thin_flaps(mesh):
    p = mesh.positions
    for side in (+1, -1):
        ear = ear_vertices(mesh) & (np.sign(p[:, 0]) == side)
        assert ear.sum() > 100
        root = dh.ear_frame(side).root
        assert np.abs(p[ear, 0]).max() - abs(root[0]) > 0.012, "the ear stands out from the head"
        extent = np.ptp(p[ear], axis=0)
        assert 0.05 < extent[1] < 0.075, "about 6 cm tall"


# --- the maps ---


def test_a_map_for_every_kind_with_the_right_channels(maps):
    assert set(maps) == set(MAP_KINDS)
    for kind, spec in MAP_KINDS.items():
        image = maps[kind]
        channels = len(spec.neutral)  # grey, RGB, or RGBA (the expressions' region masks)
        assert image.kind == kind
        assert image.data.dtype == np.uint8
        assert image.data.shape == (SIZE, SIZE, channels), kind
        assert image.color_space == spec.color_space
        assert image.source.startswith("procedural default head") or kind == "curvature", image.source
        assert image.data.std() > 0.5, f"{kind} is not a flat image"


def test_ear_mask_is_high_on_the_ears_and_zero_on_the_forehead(mesh, maps):
    ear_mask = maps["ear-mask"]
    p = mesh.positions
    for side in (+1, -1):
        ear = np.flatnonzero(ear_vertices(mesh) & (np.sign(p[:, 0]) == side))
        outer = ear[np.argsort(np.abs(p[ear, 0]))[-20:]]  # the parts farthest from the head
        assert texel(ear_mask, mesh.uvs[outer]).mean() > 0.7
    forehead = nearest_vertex(mesh, (0.0, 0.06, 0.09))
    assert texel(ear_mask, mesh.uvs[forehead])[0] < 0.02
    head_texels = ear_mask.data[: int(dh.HEAD_V_EXTENT * SIZE) - 2]
    assert head_texels.max() == 0, "nothing on the head's island glows as an ear"


def test_nose_mask_is_high_at_the_tip_and_zero_elsewhere(mesh, maps):
    nose_mask = maps["nose-mask"]
    tip = int(np.argmax(mesh.positions[:, 2]))
    assert texel(nose_mask, mesh.uvs[tip])[0] > 0.5
    for elsewhere in ((0.0, 0.06, 0.09), (0.045, -0.03, 0.075), (0.0, -0.1, 0.09)):  # forehead, cheek, chin
        assert texel(nose_mask, mesh.uvs[nearest_vertex(mesh, elsewhere)])[0] < 0.05, elsewhere


def test_colour_is_redder_at_the_lips_than_on_the_forehead(mesh, maps):
    color = maps["color"]
    lips = texel(color, mesh.uvs[nearest_vertex(mesh, (0.0, -0.074, 0.102))])
    forehead = texel(color, mesh.uvs[nearest_vertex(mesh, (0.0, 0.06, 0.09))])
    assert lips[0] / lips[1] > forehead[0] / forehead[1] + 0.2  # red over green: ~1.6 on the lips, ~1.25 on skin
    saturated = texel(maps["color-saturated"], mesh.uvs[nearest_vertex(mesh, (0.0, 0.06, 0.09))])
    assert saturated[0] / saturated[1] > forehead[0] / forehead[1]


def test_ambient_occlusion_is_darker_in_the_folds(mesh, maps):
    ao = maps["ao"]
    forehead = texel(ao, mesh.uvs[nearest_vertex(mesh, (0.0, 0.06, 0.09))])[0]
    under_chin = texel(ao, mesh.uvs[nearest_vertex(mesh, (0.0, -0.125, 0.05))])[0]
    eye_corner = texel(ao, mesh.uvs[nearest_vertex(mesh, (0.016, 0.012, 0.08))])[0]
    assert forehead > 0.9
    assert under_chin < forehead - 0.1 and eye_corner < forehead - 0.1


def test_oiliness_is_higher_on_the_t_zone_than_the_cheeks(mesh, maps):
    specular = maps["specular"]
    forehead = texel(specular, mesh.uvs[nearest_vertex(mesh, (0.0, 0.05, 0.095))])[0]
    cheek = texel(specular, mesh.uvs[nearest_vertex(mesh, (0.045, -0.03, 0.075))])[0]
    assert forehead > cheek + 0.1


def test_normal_map_is_the_height_maps_slopes_with_green_toward_the_image_top(maps):
    height = maps["height"].data[:, :, 0].astype(float)
    normal = maps["normal"].data.astype(float) / 127.5 - 1.0
    rows = slice(4, int(dh.HEAD_V_EXTENT * SIZE) - 4)  # the head's island, off its edges
    dh_drow = np.gradient(height, axis=0)[rows]
    dh_dcol = np.gradient(height, axis=1)[rows]
    # Green tilts toward the top of the image, where the surface slopes down to: +dh/drow.
    assert np.corrcoef(normal[rows, :, 1].ravel(), dh_drow.ravel())[0, 1] > 0.3
    assert np.corrcoef(normal[rows, :, 0].ravel(), -dh_dcol.ravel())[0, 1] > 0.3
    assert (normal[:, :, 2] > 0.0).all()
    blurred = maps["normal-blurred"].data.astype(float) / 127.5 - 1.0
    assert blurred[rows, :, :2].std() < 0.6 * normal[rows, :, :2].std(), "the blurred map is much smoother"


def test_perspiration_is_mostly_zero_with_small_bright_beads(maps):
    sweat = maps["perspiration"].data.astype(float) / 255.0
    assert np.median(sweat) < 0.05
    assert (sweat > 0.5).mean() < 0.1
    assert sweat.max() > 0.8


def test_refuses_a_texture_too_small_to_paint():
    with pytest.raises(ValueError, match="texture_size"):
        build_default_head(4)
