"""The GPU deformation (render/deformer.py, shaders/deform.vert) against the NumPy reference (animation/rig.py)."""

from __future__ import annotations

import numpy as np
import pytest

from dermis.animation.rig import Pose, Rig, deform
from dermis.render import vertex_layout


def _strip(n: int = 12):
    """A bent strip of quads along x, 2n vertices, with tangents along x."""
    x = np.linspace(-0.1, 0.1, n)
    positions = np.concatenate([np.stack([x, np.full(n, y), 0.01 * np.sin(9 * x)], 1) for y in (-0.02, 0.02)])
    normals = np.tile([0.0, 0.0, 1.0], (2 * n, 1))
    tangents = np.tile([1.0, 0.0, 0.0, 1.0], (2 * n, 1))
    uvs = np.concatenate([np.stack([np.linspace(0, 1, n), np.full(n, v)], 1) for v in (0.0, 1.0)])
    return (positions.astype(np.float32), normals.astype(np.float32), tangents.astype(np.float32),
            uvs.astype(np.float32))


def _rig(skinned: bool, seed: int = 3) -> Rig:
    rng = np.random.default_rng(seed)
    p, n, t, _ = _strip()
    count = len(p)
    morphs = dict(morph_names=("a", "b", "c"), morph_positions=rng.normal(0, 0.01, (3, count, 3)).astype(np.float32),
                  morph_normals=rng.normal(0, 0.2, (3, count, 3)).astype(np.float32),
                  morph_tangents=rng.normal(0, 0.2, (3, count, 3)).astype(np.float32), morph_defaults=np.zeros(3))
    if not skinned:
        return Rig(p, n, t, **morphs)
    joints = rng.integers(0, 3, (count, 4)).astype(np.uint32)
    weights = rng.random((count, 4)).astype(np.float32)
    weights /= weights.sum(1, keepdims=True)
    return Rig(p, n, t, **morphs, joints=joints, joint_weights=weights, slot_nodes=(0, 1, 2),
               inverse_binds=np.tile(np.identity(4), (3, 1, 1)))


def _slot_matrices(rng, count: int) -> np.ndarray:
    from scipy.spatial.transform import Rotation

    m = np.tile(np.identity(4), (count, 1, 1))
    m[:, :3, :3] = Rotation.random(count, random_state=7).as_matrix() * rng.uniform(0.8, 1.2, (count, 1, 3))
    m[:, :3, 3] = rng.normal(0, 0.05, (count, 3))
    return m


@pytest.mark.parametrize("skinned", [False, True])
def test_the_gpu_deforms_as_numpy_does(ctx, skinned):
    from dermis.render.deformer import Deformer

    rig = _rig(skinned)
    rng = np.random.default_rng(11)
    pose = Pose(np.array([0.7, 0.0, -0.4]), _slot_matrices(rng, 3) if skinned else np.zeros((0, 4, 4)))
    _, _, _, uvs = _strip()
    vbo = ctx.buffer(vertex_layout.interleave(rig.bind_positions, rig.bind_normals, rig.bind_tangents, uvs).tobytes())
    deformer = Deformer(ctx, rig, uvs, vbo, None)
    deformer.apply(pose)
    got = np.frombuffer(vbo.read(), np.float32).reshape(-1, vertex_layout.FLOATS)
    deformer.release()
    vbo.release()
    positions, normals, tangents = deform(rig, pose)
    np.testing.assert_allclose(got[:, 0:3], positions, atol=2e-6)
    np.testing.assert_allclose(got[:, 3:6], normals, atol=2e-5)
    np.testing.assert_allclose(got[:, 6:10], tangents, atol=2e-5)
    np.testing.assert_array_equal(got[:, 10:12], uvs)  # UVs pass through
    assert np.abs(positions - rig.bind_positions).max() > 1e-3  # the pose moved the strip


def test_too_many_weighted_targets_are_refused_in_one_line():
    from dermis.errors import DermisError
    from dermis.render.deformer import MAX_ACTIVE_MORPHS, active_morphs

    with pytest.raises(DermisError, match="at most") as caught:
        active_morphs(np.ones(MAX_ACTIVE_MORPHS + 1))
    assert "\n" not in str(caught.value)
    targets, weights = active_morphs([0.0, 0.5, 0.0, -1.0])
    assert targets.tolist() == [1, 3] and weights.tolist() == [0.5, -1.0]
