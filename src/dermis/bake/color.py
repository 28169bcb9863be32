"""Colour-map bakes: the second, saturated and reddish colour map of Eq. 1 (§3.2)."""

from __future__ import annotations

import numpy as np

from ..images import linear_to_srgb, srgb_to_linear, to_unit_float

LUMINANCE = np.array([0.2126, 0.7152, 0.0722])


def saturate_color(color_srgb: np.ndarray, amount: float = 0.6) -> np.ndarray:
    """More saturated and reddish, in linear light; sRGB uint8 in and out.

    Saturation is scaled by (1 + amount) around the luminance, then tinted toward red
    (more where the blood shows in darker areas, §3.2). At amount 0.6 this is the shader's
    stand-in for a missing map (skin_backscatter.glsl::saturate_skin_color).
    """
    c = srgb_to_linear(to_unit_float(color_srgb[..., :3]).astype(np.float64))
    y = (c @ LUMINANCE)[..., None]
    saturated = np.maximum(y + (c - y) * (1.0 + amount), 0.0)
    tint = np.array([1.0 + 0.13 * amount, 1.0 - 0.17 * amount, 1.0 - 0.25 * amount])
    out = linear_to_srgb(np.clip(saturated * tint, 0.0, 1.0))
    return np.clip(np.rint(out * 255.0), 0, 255).astype(np.uint8)
