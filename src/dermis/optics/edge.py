"""A diffusion profile's response to a straight edge: the light at signed distance x from the edge of
a lit half-plane (lit for x > 0), as a shadow's edge or a line of light across skin shows it.

    E(x) = int_{u < x} int R(|(u, y)|) dy du / int int R = 1 - int_{|x|}^inf p(r) acos(|x| / r) / pi dr  (x < 0),

p(r) = 2 pi r R(r) the profile's energy per radius (a ring of radius r > |x| has the share
acos(|x| / r) / pi of itself beyond the edge), and E(x) = 1 - E(-x). Its derivative is the profile's
line-spread function, the kernel of a separable blur that gives a straight edge exactly this response.
"""

from __future__ import annotations

import numpy as np

_RADIUS_SAMPLES = 4096
R_MAX_MM = 200.0  # far past any skin's reach


def edge_response(x_mm, profile) -> np.ndarray:
    """E(x) per channel (shape of ``x_mm`` plus 3) for ``profile(r_mm)`` giving R(r) of shape (..., 3)."""
    x = np.asarray(x_mm, np.float64)
    a = np.abs(x).reshape(-1)
    r_max = R_MAX_MM
    # each |x| gets its own log grid from |x| out, so a ring just past the edge is resolved as well as a far one
    start = np.clip(a, 1e-5, r_max / 2.0)
    r = np.geomspace(start, r_max, _RADIUS_SAMPLES, axis=1)  # (n, samples)
    weight = np.arccos(np.clip(a[:, None] / r, -1.0, 1.0)) / np.pi
    p = r[..., None] * profile(r[..., None])  # (n, samples, 3); 2 pi dropped: it cancels
    beyond = np.trapezoid(p * weight[..., None], r[..., None], axis=1)
    rr = np.geomspace(1e-5, r_max, _RADIUS_SAMPLES)
    total = np.trapezoid(rr[:, None] * profile(rr[:, None]), rr, axis=0)
    # a = 0 sits on the edge: half the energy each side (the grid above starts at 1e-5 mm, not 0)
    shadowed_side = np.where(a[:, None] < 1e-9, 0.5, beyond / total)
    response = np.where((x.reshape(-1) < 0.0)[:, None], shadowed_side, 1.0 - shadowed_side)
    return response.reshape(x.shape + (3,))
