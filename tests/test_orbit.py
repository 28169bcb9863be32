"""One orbit convention for the viewer and the batch renderer (dermis.scene.orbit)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dermis.scene.camera import Camera, CameraSpec
from dermis.scene.orbit import PITCH_LIMIT, Orbit, angles, light_vector, orbit_camera


def _front_camera():
    return Camera(np.array([0.0, 0.0, 2.0]), np.array([0.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0]), 30.0, 0.1, 10.0)


def test_turning_a_framed_camera_keeps_its_distance_target_and_field_of_view():
    spec = orbit_camera(_front_camera(), CameraSpec(view="front"), 90.0, 0.0)
    np.testing.assert_allclose(spec.position, (2.0, 0.0, 0.0), atol=1e-12)  # azimuth +90: from +X
    assert spec.target == (0.0, 0.0, 0.0) and spec.fov_y == 30.0 and spec.view == "front"
    above = orbit_camera(_front_camera(), CameraSpec(), 0.0, 30.0)
    assert angles(np.asarray(above.position))[1] == pytest.approx(30.0)


def test_every_orbit_stops_at_one_pitch_limit():
    overhead = orbit_camera(_front_camera(), CameraSpec(), 0.0, 120.0)
    assert math.radians(angles(np.asarray(overhead.position))[1]) == pytest.approx(PITCH_LIMIT)
    orbit = Orbit.looking((0.0, 5.0, 0.001), (0.0, 0.0, 0.0))  # from straight above
    assert orbit.pitch == pytest.approx(PITCH_LIMIT)


@pytest.mark.parametrize("az, el", [(0.0, 0.0), (90.0, 10.0), (-135.0, -45.0), (179.0, 80.0)])
def test_light_angles_and_vectors_are_inverse(az, el):
    assert angles(light_vector(az, el, 3.0)) == pytest.approx((az, el))
    assert np.linalg.norm(light_vector(az, el, 3.0)) == pytest.approx(3.0)
