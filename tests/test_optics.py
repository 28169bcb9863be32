"""The skin's optics without GL: the Monte-Carlo walk validated, the models against it, the [skin] table."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from typer.testing import CliRunner

from dermis.cli import app
from dermis.errors import DermisError
from dermis.optics import burley
from dermis.optics.gaussians import fit_gaussians, fit_gaussians_to_profile, gaussian_per_mm2
from dermis.optics.medium import MEDIA, SKIN1, SKIN2, SkinMedium, medium_from_table
from dermis.optics.random_walk import random_walk, stored_walk
from dermis.optics.reflectance import (RD_MODELS, better_dipole_rd, chandrasekhar_h, chandrasekhar_rd, dipole_energy_within,
                                       dipole_profile_per_mm2, dipole_rd, fresnel_diffuse_reflectance, fresnel_moments,
                                       transport_balance, transport_rd)

runner = CliRunner()


# --- the walk, validated ---------------------------------------------------------------------------
def test_h_function_known_value():
    """Chandrasekhar's table: H(1) = 2.9078 for a conservative isotropic medium; H(0) = 1 always."""
    assert float(chandrasekhar_h(1.0, 1.0)) == pytest.approx(2.9078, abs=2e-4)
    assert float(chandrasekhar_h(0.0, 0.9)) == pytest.approx(1.0, abs=1e-6)
    assert chandrasekhar_rd(0.0) == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("albedo", [0.5, 0.9])
def test_walk_without_a_boundary_matches_the_h_function(albedo):
    """eta = 1, normal incidence: total reflectance 1 - H(1) sqrt(1 - albedo), exactly [Chandrasekhar 1960]."""
    exact = chandrasekhar_rd(albedo)
    walk = random_walk(albedo * 2.0, (1.0 - albedo) * 2.0, 1.0, 20_000, seed=(7, int(albedo * 100)))
    assert abs(walk.reflectance - exact) < 4.0 * walk.reflectance_se + 1e-4, (walk.reflectance, walk.reflectance_se, exact)
    assert walk.reflectance_se / walk.reflectance < 0.02
    # the solved transport equation is exact too (to its grid)
    assert float(transport_rd(albedo, 1.0)) == pytest.approx(exact, abs=2e-5)


def test_slab_conserves_energy():
    """A 1 mm slab: reflected + transmitted + absorbed = launched (+ the roulette's net, which is ~0)."""
    walk = random_walk(1.0, 0.1, 1.4, 10_000, seed=3, thickness_mm=1.0)
    total = walk.reflectance + walk.transmittance + walk.absorbed
    assert total == pytest.approx(1.0 + walk.roulette, abs=1e-9)
    assert abs(walk.roulette) < 5e-3
    assert walk.transmittance > 0.2 and walk.reflectance > 0.05 and walk.absorbed > 0.05
    # a clear absorbing slab: Beer-Lambert with the two faces' Fresnel reflections, bounced to the end
    tau, r0 = 0.7, ((1.4 - 1.0) / 2.4) ** 2
    clear = random_walk(0.0, tau, 1.4, 20_000, seed=4, thickness_mm=1.0)
    e = math.exp(-tau)
    assert clear.transmittance == pytest.approx((1 - r0) * e / (1 - (r0 * e) ** 2), abs=5 * clear.transmittance_se + 1e-3)
    assert clear.reflectance + clear.transmittance + clear.absorbed == pytest.approx(1.0 + clear.roulette, abs=1e-9)


def test_walk_with_a_boundary_matches_the_transport_solution():
    walk = random_walk(0.84, 0.16, 1.4, 20_000, seed=5)
    solved = float(transport_rd(0.84, 1.4))
    assert abs(walk.reflectance - solved) < 4.0 * walk.reflectance_se + 2e-4
    reflected, absorbed = transport_balance(0.84, 1.4)
    assert reflected + absorbed == pytest.approx(1.0, abs=2e-3)


def test_walk_refuses_bad_input():
    for args, kwargs in (((-1.0, 0.1), {}), ((1.0, 0.1, 0.5), {}), ((1.0, 0.1, 1.4, 0), {}),
                         ((1.0, 0.1), {"thickness_mm": 0.0}), ((0.0, 0.0), {})):
        with pytest.raises(DermisError):
            random_walk(*args, **kwargs)


# --- the stored walks and the models ----------------------------------------------------------------
@pytest.mark.parametrize("name", sorted(MEDIA))
def test_stored_walks(name):
    walk = stored_walk(name)
    medium = MEDIA[name]
    assert walk.sigma_a_per_mm == medium.sigma_a and walk.eta == medium.eta
    assert np.all(walk.reflectance_se / walk.reflectance < 0.005)  # the brief's bound; 4e6 photons give < 0.1 %
    # the profile's annuli hold the whole Rd
    np.testing.assert_allclose(walk.bin_energy.sum(axis=0) + walk.beyond, walk.reflectance, rtol=1e-4)
    # the real-time albedo's model matches the walk within its error; the dipole does not
    solved = transport_rd(medium.reduced_albedo, medium.eta)
    assert np.all(np.abs(solved - walk.reflectance) < 4 * walk.reflectance_se + 3e-4), (solved, walk.reflectance)
    assert np.max(np.abs(dipole_rd(medium.reduced_albedo) / walk.reflectance - 1)) > 0.05


def test_reflectance_models_basics():
    for model, fn in RD_MODELS.items():
        values = fn(np.array([0.0, 0.5, 0.9]), 1.4)
        assert values[0] == pytest.approx(0.0, abs=1e-9), model
        assert np.all(np.diff(values) > 0), model
    two_c1, three_c2 = fresnel_moments(1.4)
    assert two_c1 == pytest.approx(float(fresnel_diffuse_reflectance(1.4)), rel=0.01)
    assert 0 < three_c2 < 1 and fresnel_moments(1.0) == (0.0, 0.0)
    assert float(better_dipole_rd(1.0)) == pytest.approx(1.0, abs=1e-9)
    # the dipole's R(r) integrates to its Rd, in closed form and numerically
    np.testing.assert_allclose(dipole_energy_within(np.inf, SKIN1.sigma_s_prime, SKIN1.sigma_a), SKIN1.dipole_albedo)
    r = np.geomspace(1e-4, 200.0, 20001)[:, None]
    numeric = np.trapezoid(2 * math.pi * r * dipole_profile_per_mm2(r, SKIN1.sigma_s_prime, SKIN1.sigma_a), r, axis=0)
    np.testing.assert_allclose(numeric, SKIN1.dipole_albedo, rtol=1e-4)


# --- Burley and the Gaussians -----------------------------------------------------------------------------
def test_burley_profile_integrates_to_the_albedo():
    albedo = np.array([0.6, 0.3, 0.1])
    d = burley.shape_length_mm(albedo, np.array([1.3, 0.95, 0.67]))
    r = np.geomspace(1e-7, 500.0, 200001)[:, None]
    total = np.trapezoid(2 * math.pi * r * burley.profile_per_mm2(r, albedo, d), r, axis=0)
    np.testing.assert_allclose(total, albedo, rtol=1e-4)
    np.testing.assert_allclose(burley.annulus_energy([0.0, np.inf], albedo, d)[0], albedo)
    radii = burley.energy_radii_mm(d)
    for k, p in enumerate(burley.ENERGY_FRACTIONS):
        np.testing.assert_allclose(burley.energy_fraction(radii[k], d), p, atol=1e-12)
    assert np.all(np.diff(radii, axis=0) > 0)
    assert float(burley.shape_searchlight(0.8)) == pytest.approx(1.05)
    assert float(burley.shape_diffuse_surface(0.8)) == pytest.approx(1.1)


def test_gaussian_fit_weights_sum_to_the_profile_total():
    albedo = SKIN1.realtime_albedo
    d = burley.shape_length_mm(albedo, SKIN1.mean_free_path_mm)
    fit = fit_gaussians_to_profile(lambda r: burley.profile_per_mm2(np.asarray(r)[:, None], albedo, d), albedo)
    assert fit.variances_mm2.shape == (6,) and fit.weights.shape == (6, 3)
    assert np.all(fit.weights >= 0) and np.all(np.diff(fit.variances_mm2) > 0)
    np.testing.assert_allclose(fit.total, albedo, rtol=1e-6)
    assert fit.error < 0.08
    # the fitted profile, evaluated, is the weighted sum of unit-energy Gaussians
    r = np.array([0.1, 1.0, 5.0])
    np.testing.assert_allclose(fit.profile_per_mm2(r), gaussian_per_mm2(r[:, None], fit.variances_mm2) @ fit.weights)
    np.testing.assert_allclose(fit.annulus_energy([0.0, np.inf])[0], albedo, rtol=1e-9)


def test_gaussian_fit_to_the_walk():
    walk = stored_walk("skin2")
    fit = fit_gaussians(walk.edges_mm, walk.bin_energy, walk.reflectance, count=4)
    np.testing.assert_allclose(fit.total, walk.reflectance, rtol=1e-6)
    with pytest.raises(DermisError):
        fit_gaussians(walk.edges_mm, walk.bin_energy, walk.reflectance, count=2)


# --- the medium and the [skin] table --------------------------------------------------------------------------
def test_skin_table_builds_media():
    assert medium_from_table({}, "s: skin") is SKIN1
    assert medium_from_table({"medium": "skin2"}, "s: skin") is SKIN2
    custom = medium_from_table({"sigma_a": [0.1, 0.2, 0.3], "sigma_s_prime": [1, 2, 3], "eta": 1.33}, "s: skin")
    assert custom.sigma_a == (0.1, 0.2, 0.3) and custom.sigma_s_prime == (1.0, 2.0, 3.0) and custom.eta == 1.33
    scaled = medium_from_table({"medium": "skin1", "mfp_scale": [2.0, 1.0, 0.5]}, "s: skin")
    np.testing.assert_allclose(scaled.mean_free_path_mm, SKIN1.mean_free_path_mm * [2.0, 1.0, 0.5])
    np.testing.assert_allclose(scaled.reduced_albedo, SKIN1.reduced_albedo)  # distances scale, albedos stay


@pytest.mark.parametrize("table, key", [
    ({"colour": "skin1"}, "colour"),
    ({"medium": "skin3"}, "medium"),
    ({"medium": 1}, "medium"),
    ({"medium": "skin1", "sigma_a": [0.1, 0.1, 0.1]}, "sigma_a"),
    ({"sigma_a": [0.1, 0.1, 0.1]}, "sigma_s_prime"),
    ({"sigma_a": [0.1, 0.1], "sigma_s_prime": [1, 1, 1]}, "sigma_a"),
    ({"sigma_a": [0.1, -0.1, 0.1], "sigma_s_prime": [1, 1, 1]}, "sigma_a[1]"),
    ({"sigma_a": [0.1, 0.1, 0.1], "sigma_s_prime": [1, float("nan"), 1]}, "sigma_s_prime[1]"),
    ({"sigma_a": [0.1, 0.1, 0.1], "sigma_s_prime": [1, 1, True]}, "sigma_s_prime[2]"),
    ({"sigma_a": [0.0, 0.1, 0.1], "sigma_s_prime": [0, 1, 1]}, "sigma_s_prime[0]"),
    ({"sigma_a": [10**400, 0.1, 0.1], "sigma_s_prime": [1, 1, 1]}, "sigma_a[0]"),
    ({"eta": 0.9}, "eta"),
    ({"eta": "1.4"}, "eta"),
    ({"eta": float("inf")}, "eta"),
    ({"mfp_scale": 2.0}, "mfp_scale"),
    ({"mfp_scale": [1, 0, 1]}, "mfp_scale[1]"),
])
def test_skin_table_errors_name_the_key(table, key):
    with pytest.raises(DermisError) as caught:
        medium_from_table(table, "scene.toml: skin")
    message = str(caught.value)
    assert "\n" not in message and message.startswith("scene.toml: skin")
    assert key.split("[")[0] in message and (("[" not in key) or key in message), message


def test_skin_table_in_a_scene_file(tmp_path):
    import dataclasses

    import dermis
    from dermis.scene.scene import Scene

    (tmp_path / "tri.obj").write_text("v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n")
    scene_path = tmp_path / "scene.toml"
    scene_path.write_text('mesh = "tri.obj"\nunits_per_meter = 1\n[skin]\nmedium = "skin2"\neta = 1.33\n', encoding="utf-8")
    scene = dermis.load_scene(scene_path)
    assert isinstance(scene.skin, SkinMedium) and scene.skin.sigma_a == SKIN2.sigma_a and scene.skin.eta == 1.33
    assert {f.name: f.default for f in dataclasses.fields(Scene)}["skin"] is SKIN1
    scene_path.write_text("skin = 3\n", encoding="utf-8")
    with pytest.raises(DermisError, match=r"scene.toml: skin: expected a table"):
        dermis.load_scene(scene_path)
    scene_path.write_text("[skin]\nsigma_a = [1, 1, 1]\n", encoding="utf-8")
    result = runner.invoke(app, ["render", str(scene_path), "--out", str(tmp_path / "x.png")])
    assert result.exit_code == 2 and "skin.sigma_s_prime" in " ".join(result.output.split()), result.output


def test_the_compare_harness_albedo_is_the_transport_rd():
    from dermis.optics.skin_albedo import realtime_albedo_map

    # a scene without a colour map: Rd alone, the transport equation's, not the dipole's
    albedo = realtime_albedo_map(None, SKIN1).data[0, 0]
    np.testing.assert_allclose(albedo, SKIN1.realtime_albedo, rtol=1e-6)
    assert not np.allclose(albedo, SKIN1.dipole_albedo, rtol=0.05)


# --- the command --------------------------------------------------------------------------------------------
def test_profile_json():
    result = runner.invoke(app, ["profile", "--medium", "skin2", "--json"])
    assert result.exit_code == 0, result.output
    data = json.loads(result.output)
    assert data["medium"] == "skin2" and [c["channel"] for c in data["channels"]] == ["r", "g", "b"]
    for ch in data["channels"]:
        assert set(ch["rd"]) >= {"monte_carlo", "monte_carlo_se", "dipole", "transport", "better-dipole"}
        assert set(ch["profile_error"]) == {"burley", "burley-fit", "gaussians", "dipole"}
        assert all(0 <= v < 2 for v in ch["profile_error"].values())
        assert ch["profile_error"]["gaussians"] < ch["profile_error"]["burley"]
        mc = ch["energy_radii_mm"]["monte_carlo"]
        assert 0 < mc["50%"] < mc["90%"] < mc["99%"]
        assert abs(ch["rd_relative_error"]["transport"]) < 0.005
    result = runner.invoke(app, ["profile", "--medium", "skin9"])
    assert result.exit_code == 2 and "skin1 or skin2" in result.output


def test_profile_table_and_plot(tmp_path):
    plot = tmp_path / "profile.png"
    result = runner.invoke(app, ["profile", "--plot", str(plot)])
    assert result.exit_code == 0, result.output
    assert plot.stat().st_size > 10_000 and "Monte Carlo" in result.output and "burley" in result.output


def test_a_medium_inverted_from_an_albedo_reflects_that_albedo():
    """The path tracer's medium for a colour map: the transport Rd inverted per channel, round trip within 1e-6."""
    from dermis.optics.skin_albedo import medium_for_albedo, reduced_albedo_for

    rd = [0.6, 0.35, 0.05]
    medium = medium_for_albedo(rd, SKIN1)
    np.testing.assert_allclose(medium.realtime_albedo, rd, atol=1e-6)
    np.testing.assert_allclose(medium.sigma_t_prime, SKIN1.sigma_t_prime, rtol=1e-12)
    with pytest.raises(ValueError, match="outside what a medium reflects"):
        reduced_albedo_for([0.5, 1.0, 0.5])


def test_the_reference_medium_is_the_colour_maps_brightest_skin():
    """reference_medium: a map's 99th percentile is its medium's Rd (at the scene skin's sigma_t'), so Rd x m is the
    map itself below that percentile; a uniform map of skin1's own Rd is skin1 itself (the sphere's); no map, the
    skin; a white map, the brightest medium there is. Its profile length is skin1's mean free path over s(A)."""
    from dermis.optics.burley import shape_searchlight
    from dermis.optics.skin_albedo import albedo_modulation, measured_like, reference_medium
    from dermis.optics.transmittance import mean_free_path_mm, skin_shape_length_mm
    from dermis.scene.maps import MapImage

    rng = np.random.default_rng(3)
    albedo = rng.uniform([0.3, 0.15, 0.1], [0.7, 0.45, 0.35], (32, 32, 3)).astype(np.float32)
    color = MapImage("color", albedo, "linear", "test")
    medium = reference_medium(color, SKIN2)
    np.testing.assert_allclose(medium.realtime_albedo, np.percentile(albedo.reshape(-1, 3), 99, axis=0), rtol=1e-5)
    np.testing.assert_allclose(medium.sigma_t_prime, SKIN2.sigma_t_prime, rtol=1e-12)
    below = (albedo < np.percentile(albedo.reshape(-1, 3), 99, axis=0)).all(axis=2)
    np.testing.assert_allclose((albedo_modulation(color) * medium.realtime_albedo)[below], albedo[below], rtol=1e-4)
    assert measured_like(medium) is SKIN2 and measured_like(SkinMedium("other", (1, 1, 1), (0.1, 0.1, 0.1))) is None
    np.testing.assert_allclose(skin_shape_length_mm(medium),
                               mean_free_path_mm(SKIN2) / shape_searchlight(medium.realtime_albedo), rtol=1e-9)
    uniform = MapImage("color", np.broadcast_to(SKIN1.realtime_albedo.astype(np.float32), (4, 4, 3)).copy(), "linear", "u")
    assert reference_medium(uniform, SKIN1) is SKIN1 and reference_medium(None, SKIN2) is SKIN2
    white = reference_medium(MapImage("color", np.ones((4, 4, 3), np.float32), "linear", "white"), SKIN1)
    assert np.all(white.realtime_albedo > 0.9) and np.all(white.sigma_a_per_mm > 0)
