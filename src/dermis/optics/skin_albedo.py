"""The skin's albedo from a colour map, as the physical look and the path-traced reference take it.

The physical look takes the colour map in linear light (:func:`linear_rgb`) as the skin's albedo itself
(skin_albedo.glsl). A path tracer needs a medium instead: :func:`reference_medium` inverts the map's 99th
percentile per channel to the medium whose total diffuse reflectance Rd it is (at the scene's measured
skin's sigma_t', so light travels as far in it), and the rest of the map's variation is a filter in the
boundary: m = the map / that percentile, clipped to 1 (:func:`albedo_modulation`), sqrt(m) at each
crossing (reference.mitsuba_scene). The skin the path tracer sees then reflects Rd x m = the map (up to
its brightest percent) under uniform light; the compare harness hands the real-time side exactly that
(:func:`realtime_albedo_map`).
"""

from __future__ import annotations

import numpy as np

from .medium import MEDIA, SkinMedium

MODULATION_PERCENTILE = 99.0


def linear_rgb(color_map) -> np.ndarray:
    """A colour map's (H, W, 3) values in linear light, float64 (a grey map's grey in all three)."""
    from ..images import srgb_to_linear, to_unit_float

    values = to_unit_float(np.asarray(color_map.data))
    if color_map.color_space == "srgb":
        values = srgb_to_linear(values)
    values = np.asarray(values, np.float64)
    if values.shape[2] < 3:  # grey, or grey and alpha: the grey channel for all three
        values = np.repeat(values[..., :1], 3, axis=2)
    return values[..., :3]


def pigment_scale(color_map) -> np.ndarray:
    """1 / the colour map's 99th percentile per channel in linear light (3,): m = min(colour x this, 1).
    The compare harness's and the path tracer's pigment modulation."""
    if color_map is None:
        return np.ones(3)
    scale = np.percentile(linear_rgb(color_map).reshape(-1, 3), MODULATION_PERCENTILE, axis=0)
    return 1.0 / np.where(scale > 1e-6, scale, 1.0)


def albedo_modulation(color_map) -> np.ndarray:
    """m(uv), (H, W, 3) float32 in [0, 1]: how the colour map modulates the skin's albedo.

    The colour map in linear light, divided per channel by its 99th percentile and clipped to 1:
    the map brings the spatial variation (lips, brows, freckles, stubble) and the scattering
    coefficients the skin's average colour. The real-time albedo is Rd * m; the path tracer
    filters light by sqrt(m) each time it crosses the skin's boundary (in and out: m). ``None``
    (a scene without a colour map) gives a uniform 1.
    """
    if color_map is None:
        return np.ones((1, 1, 3), np.float32)
    return np.clip(linear_rgb(color_map) * pigment_scale(color_map), 0.0, 1.0).astype(np.float32)


def skin_tones(color_map) -> dict:
    """The colour map, and two other skin tones made from it, as linear MapImages: a darker one (more
    melanin, absorbing most in blue) and a paler one (the map pulled toward white). The docs' tones picture
    and the white-furnace tests render these three."""
    from ..scene.maps import MapImage

    albedo = linear_rgb(color_map).astype(np.float32)
    tones = {"as scanned": albedo, "darker": albedo * np.float32([0.45, 0.33, 0.27]),
             "paler": 1.0 - (1.0 - albedo) * np.float32(0.6)}
    return {name: MapImage("color", np.ascontiguousarray(a, np.float32), "linear", f"the colour map, {name}")
            for name, a in tones.items()}


def realtime_albedo_map(color_map, medium: SkinMedium):
    """The compare harness's colour map for ``medium``: Rd * m(uv), linear float32, Rd the transport equation's
    (:attr:`SkinMedium.realtime_albedo`)."""
    from ..scene.maps import MapImage

    albedo = albedo_modulation(color_map) * medium.realtime_albedo.astype(np.float32)
    source = getattr(color_map, "source", "uniform")
    return MapImage("color", np.ascontiguousarray(albedo, np.float32), "linear",
                    f"transport albedo of {medium.name} x the colour map ({source})")


def reduced_albedo_for(rd, eta: float = 1.4) -> np.ndarray:
    """alpha' per channel whose semi-infinite medium reflects ``rd`` under a boundary of index ``eta``: the
    transport equation's Rd (optics.reflectance.transport_rd, which matches the Monte-Carlo walk) inverted,
    by Brent's method on alpha' in (0, 1). The inverse the path tracer needs to scatter as a colour map
    says (Rd = A), where the real-time look takes A directly."""
    from scipy.optimize import brentq

    from .reflectance import transport_rd

    target = np.clip(np.asarray(rd, np.float64), 0.0, None)
    top = float(transport_rd(0.9999, eta))  # the brightest a medium with this boundary gets, just below white
    if (target <= 0.0).any() or (target >= top).any():
        raise ValueError(f"Rd {np.round(target, 4).tolist()} is outside what a medium reflects (0 to {top:.4f})")
    return np.array([brentq(lambda a, t=t: float(transport_rd(a, eta)) - t, 1e-9, 0.9999, xtol=1e-8) for t in target])


def medium_for_albedo(rd, like: SkinMedium) -> SkinMedium:
    """A medium of ``like``'s reduced extinction sigma_t' (so its light travels as far) whose total diffuse
    reflectance is ``rd`` per channel: sigma_s' = alpha' sigma_t', sigma_a = (1 - alpha') sigma_t'."""
    alpha = reduced_albedo_for(rd, like.eta)
    sigma_t = like.sigma_t_prime
    return SkinMedium(f"{like.name} at Rd {', '.join(f'{v:.3f}' for v in np.asarray(rd, np.float64))}",
                      tuple(float(v) for v in alpha * sigma_t), tuple(float(v) for v in (1.0 - alpha) * sigma_t),
                      like.eta, source=f"inverted from an albedo, sigma_t' of {like.name}")


def reference_medium(color_map, like: SkinMedium) -> SkinMedium:
    """The homogeneous medium a path tracer fills a scene of this colour map with: ``like``'s sigma_t' and the
    reduced albedo whose Rd is the map's 99th percentile per channel in linear light (the brightest skin of
    the map; :func:`albedo_modulation` filters the rest down to the map). ``like`` itself where the scene
    has no colour map, or where the map's percentile is ``like``'s own Rd (a uniform map of it: the sphere's).
    A map brighter than a medium reflects (white) is taken at the brightest one, 0.1 % below it."""
    if color_map is None:
        return like
    target = 1.0 / pigment_scale(color_map)
    if np.allclose(target, like.realtime_albedo, rtol=1e-5, atol=1e-6):
        return like
    from .reflectance import transport_rd

    top = float(transport_rd(0.9999, like.eta))
    return medium_for_albedo(np.clip(target, 1e-4, top * 0.999), like)


def measured_like(medium: SkinMedium) -> SkinMedium | None:
    """The measured skin (optics.medium.MEDIA) ``medium`` is, or has the reduced extinction sigma_t' of (a
    medium :func:`medium_for_albedo` made from it); None for other coefficients."""
    for base in MEDIA.values():
        if base == medium or (base.eta == medium.eta and np.allclose(base.sigma_t_prime, medium.sigma_t_prime, rtol=1e-9)):
            return base
    return None
