"""Ear and nose translucency masks (§5.2, Eq. 3) baked from a head mesh's shape.

The translucency term lets light bleed through the parts of a head thin enough
for it: the ears seen from the side, the nose seen from the front. The masks
that say where those parts are are usually painted by hand; this bake derives
them from the geometry, so a scanned head gets them automatically:

* the *thickness* under every texel (:mod:`dermis.bake.thickness`), and
* a few landmarks found on the mesh, in dermis' head conventions (+Y up, the face
  looking toward +Z, head roughly centred in x): the crown (the highest point),
  the head's centre line (the middle of the cranium a few centimetres below the
  crown), the nose tip (the frontmost point near the centre line between the
  crown and the chin), and the head's half-width at the height of the ears.

Ear mask: thin (a few mm, fading out by 20 mm), far to the side (|x - centre| beyond
about half the head's half-width at ear height), at the ears' height, and well
behind the face's front (which keeps out the thin eyelids and lips).
Nose mask: a soft region round the nose tip, the tip and wings (the bony bridge
and the upper lip fade out), in front of the cheeks, brighter where it is thin
(the wings and nostril rims). Every threshold is in millimetres, turned into mesh
units with ``units_per_meter``. Both masks are blurred a few texels (inside the
UV islands) and dilated past the islands' borders. numpy/scipy + Embree; no GL.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from .ao import MeshRays
from .thickness import thickness_at_texels
from .uv_raster import dilate, rasterize_uv

MASK_DILATION = 8  # texels past the UV islands' borders
BLUR_SIGMA_AT_512 = 1.5  # texels of gaussian blur at 512 (scaled with the map size)

# Ears (millimetres; fractions of the head's half-width at ear height).
EAR_THIN_MM = (6.0, 20.0)  # fully thin below the first, not thin above the second
EAR_LATERAL = (0.45, 0.62)  # |x - centre| / half-width: fading in between
EAR_BAND_MM = (-45.0, -25.0, 65.0, 85.0)  # heights relative to the nose tip: rise, full, full, fall
EAR_BEHIND_FACE_MM = (70.0, 95.0)  # depth behind the nose tip over which the mask fades in
# Nose (millimetres, relative to the nose tip).
NOSE_HALF_WIDTH_MM = 26.0
NOSE_UP_MM, NOSE_DOWN_MM = 26.0, 13.0  # reach above and below the region's centre
NOSE_CENTRE_BELOW_TIP_MM = 4.0  # the wings sit a little below the tip
NOSE_FRONT_MM = (42.0, 16.0)  # depth behind the tip: none at the first, full at the second
NOSE_THIN_MM = (8.0, 40.0)  # thin nostril rims and wings glow more


@dataclass(frozen=True)
class HeadLandmarks:
    """Landmarks of a head mesh, in mesh units."""

    crown_y: float
    centre_x: float
    nose_tip: np.ndarray  # (3,)
    ear_half_width: tuple[float, float]  # max |x - centre_x| at ear height, on the -X and +X side
    mm: float  # mesh units in one millimetre


def _smoothstep(edge0, edge1, x):
    t = np.clip((np.asarray(x, np.float64) - edge0) / (edge1 - edge0), 0.0, 1.0)
    return t * t * (3.0 - 2.0 * t)


def find_landmarks(positions: np.ndarray, units_per_meter: float) -> HeadLandmarks:
    """Crown, centre line, nose tip and ear-height half-widths of a head (+Y up, facing +Z)."""
    if not units_per_meter > 0:
        raise ValueError(f"units_per_meter must be positive; got {units_per_meter!r}")
    p = np.asarray(positions, np.float64)
    mm = units_per_meter / 1000.0
    crown = p[:, 1].max()
    cranium = p[(p[:, 1] < crown - 40 * mm) & (p[:, 1] > crown - 90 * mm)]
    if len(cranium) == 0:
        cranium = p
    centre_x = 0.5 * (cranium[:, 0].min() + cranium[:, 0].max())
    face = p[(p[:, 1] < crown - 80 * mm) & (p[:, 1] > crown - 230 * mm) & (np.abs(p[:, 0] - centre_x) < 25 * mm)]
    if len(face) == 0:  # not a head at this scale: take the frontmost point
        face = p
    nose = face[np.argmax(face[:, 2])]
    band = p[(p[:, 1] > nose[1] + EAR_BAND_MM[1] * mm) & (p[:, 1] < nose[1] + EAR_BAND_MM[2] * mm)]
    if len(band) == 0:
        band = p
    lateral = band[:, 0] - centre_x
    left = -lateral[lateral < 0].min() if (lateral < 0).any() else 75 * mm
    right = lateral[lateral > 0].max() if (lateral > 0).any() else 75 * mm
    return HeadLandmarks(float(crown), float(centre_x), nose, (float(left), float(right)), mm)


def ear_mask_at(points: np.ndarray, thickness: np.ndarray, marks: HeadLandmarks) -> np.ndarray:
    """Ear translucency (0..1) at surface points with their thickness (mesh units)."""
    mm = marks.mm
    x, y, z = points[:, 0] - marks.centre_x, points[:, 1], points[:, 2]
    thin = _smoothstep(EAR_THIN_MM[1] * mm, EAR_THIN_MM[0] * mm, thickness)
    half = np.where(x < 0.0, marks.ear_half_width[0], marks.ear_half_width[1])
    lateral = _smoothstep(EAR_LATERAL[0], EAR_LATERAL[1], np.abs(x) / half)
    rise0, rise1, fall0, fall1 = (marks.nose_tip[1] + v * mm for v in EAR_BAND_MM)
    band = _smoothstep(rise0, rise1, y) * _smoothstep(fall1, fall0, y)
    behind = _smoothstep(marks.nose_tip[2] - EAR_BEHIND_FACE_MM[0] * mm, marks.nose_tip[2] - EAR_BEHIND_FACE_MM[1] * mm, z)
    return thin * lateral * band * behind


def nose_mask_at(points: np.ndarray, thickness: np.ndarray, marks: HeadLandmarks) -> np.ndarray:
    """Nose translucency (0..1): the tip and wings, fading over the bridge, the lip and the cheeks."""
    mm = marks.mm
    tip = marks.nose_tip
    dx = (points[:, 0] - tip[0]) / (NOSE_HALF_WIDTH_MM * mm)
    rel_y = points[:, 1] - (tip[1] - NOSE_CENTRE_BELOW_TIP_MM * mm)
    dy = rel_y / (np.where(rel_y > 0.0, NOSE_UP_MM, NOSE_DOWN_MM) * mm)
    region = 1.0 - _smoothstep(0.3, 1.0, np.hypot(dx, dy))
    front = _smoothstep(tip[2] - NOSE_FRONT_MM[0] * mm, tip[2] - NOSE_FRONT_MM[1] * mm, points[:, 2])
    thin = _smoothstep(NOSE_THIN_MM[1] * mm, NOSE_THIN_MM[0] * mm, thickness)
    return np.clip(region * front * (0.8 + 0.4 * thin), 0.0, 1.0)


def _masked_blur(image: np.ndarray, mask: np.ndarray, sigma: float) -> np.ndarray:
    """Gaussian blur that only averages covered texels (no background pulled in at borders)."""
    from scipy.ndimage import gaussian_filter

    weight = gaussian_filter(mask.astype(np.float64), sigma, mode="constant")
    blurred = gaussian_filter(np.where(mask, image, 0.0), sigma, mode="constant")
    return np.where(mask, blurred / np.maximum(weight, 1e-12), 0.0)


def bake_masks(
    mesh,
    units_per_meter: float,
    size: int = 1024,
    rays: int = 16,
    seed: int = 0,
    progress: Callable[[float], None] | None = None,
) -> dict[str, np.ndarray]:
    """``{"ear-mask": ..., "nose-mask": ...}``: (size, size) float32 maps in [0, 1] for ``mesh``.

    ``units_per_meter`` gives the millimetre thresholds their size in mesh units
    (1.0 for a head in metres). ``rays`` thickness rays per texel, deterministic for a
    ``seed``; ``progress(fraction)`` after every chunk of rays.
    """
    surface = rasterize_uv(mesh, size)
    caster = MeshRays(mesh)
    marks = find_landmarks(mesh.positions, units_per_meter)
    shape = (surface.size, surface.size)
    ear = np.zeros(shape)
    nose = np.zeros(shape)
    if surface.mask.any():
        thickness = thickness_at_texels(surface, caster, rays, seed, progress)
        points = surface.positions[surface.mask].astype(np.float64)
        ear[surface.mask] = ear_mask_at(points, thickness, marks)
        nose[surface.mask] = nose_mask_at(points, thickness, marks)
    elif progress is not None:
        progress(1.0)
    sigma = BLUR_SIGMA_AT_512 * surface.size / 512.0
    result = {}
    for name, image in (("ear-mask", ear), ("nose-mask", nose)):
        if sigma > 0.3:
            image = _masked_blur(image, surface.mask, sigma)
        image = dilate(np.clip(image, 0.0, 1.0).astype(np.float32), surface.mask, MASK_DILATION)
        result[name] = image
    return result


EMPTY_MASK = 1.0 / 255.0  # a mask no texel of which reaches one 8-bit level holds nothing


def empty_mask_notice(kind: str, units_per_meter: float) -> str:
    return (f"the {kind} came out empty (no part of the mesh is thin and placed like {'an ear' if kind == 'ear-mask' else 'a nose'} "
            f"at {units_per_meter:.4g} units per metre); check --units-per-meter, and that the head is +Y up facing +Z; "
            "the mask is not written")
