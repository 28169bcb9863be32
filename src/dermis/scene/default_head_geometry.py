"""The default head's shape: its signed-distance function, the rays that parameterise it, the ear shells, and
the texture's layout (numpy, no randomness). default_head builds the mesh from it and default_head_maps paints
the maps from the same functions, so features lie where the geometry has them.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

# Layout of the texture: the head's island on top, one strip of ear islands below.
HEAD_V_EXTENT = 0.78  # the head island spans v in [0, HEAD_V_EXTENT]
EAR_ISLANDS = {+1: (0.51, 0.80, 0.99, 0.99), -1: (0.01, 0.80, 0.49, 0.99)}  # side: u0, v0, u1, v1

# Mesh resolution: about the paper's 3,500 vertices.
HEAD_COLUMNS = 64  # round the head, plus one duplicate column on the seam
HEAD_ROWS = 41  # crown (a pole) to the neck's open end
EAR_COLUMNS = 26  # round each ear's rim, plus the seam duplicate (its rows: see _EAR_PSI_ROWS)
MAP_GRID_REFINE = 2  # the maps sample the head twice as finely as the mesh

# Ray set-up (metres): the start inside the head, the neck whose end is open.
RAY_ORIGIN = np.array([0.0, -0.005, -0.01])
NECK_CENTRE_Z, NECK_RADII = -0.03, (0.057, 0.058)  # the neck's cross-section at its open end: axis z, semi-axes x, z
NECK_END_Y = -0.18  # the neck is cut here, horizontally
NECK_LEAN = 0.2  # dz/dy of the neck's axis
LOWEST_POLAR = np.radians(150.0)  # polar angle of the last row's rays
SLIDE_START_V = 0.80  # below this v the ray start slides down the neck
RAY_NEAR, RAY_FAR = 0.04, 0.2  # every ray is inside the head at RAY_NEAR and outside at RAY_FAR


# --- signed-distance primitives (points as separate x, y, z arrays, for speed) ---


def _ellipsoid(x, y, z, centre, radii):
    """Approximate distance to an ellipsoid (exact near its surface, a bound elsewhere)."""
    qx, qy, qz = (x - centre[0]) / radii[0], (y - centre[1]) / radii[1], (z - centre[2]) / radii[2]
    k0 = np.sqrt(qx * qx + qy * qy + qz * qz)
    k1 = np.sqrt((qx / radii[0]) ** 2 + (qy / radii[1]) ** 2 + (qz / radii[2]) ** 2)
    return k0 * (k0 - 1.0) / np.maximum(k1, 1e-9)


def _tapered_capsule(x, y, z, a, b, ra, rb):
    """Distance to a capsule whose radius goes from ``ra`` at ``a`` to ``rb`` at ``b``."""
    ba = np.subtract(b, a)
    px, py, pz = x - a[0], y - a[1], z - a[2]
    t = np.clip((px * ba[0] + py * ba[1] + pz * ba[2]) / float(ba @ ba), 0.0, 1.0)
    dx, dy, dz = px - ba[0] * t, py - ba[1] * t, pz - ba[2] * t
    return np.sqrt(dx * dx + dy * dy + dz * dz) - (ra + (rb - ra) * t)


def _smin(a, b, k):
    """Polynomial smooth minimum: a union that fillets the join over about ``k`` metres."""
    h = np.clip(0.5 + 0.5 * (b - a) / k, 0.0, 1.0)
    return b + (a - b) * h - k * h * (1.0 - h)


def _smax(a, b, k):
    """Smooth maximum: carves ``-b`` out of ``a`` with a rounded edge."""
    return -_smin(-a, -b, k)


# --- the head, feature by feature (paired features use |x|, so the head is symmetric) ---


def _cranium(x, y, z):
    # Slightly wider behind the ears than in front, as a skull is.
    widen = 1.0 + 0.06 * np.clip(-(z + 0.01) / 0.1, -1.0, 1.0)
    vault = _ellipsoid(x / widen, y, z, (0.0, 0.02, -0.006), (0.073, 0.094, 0.099))
    # The frontal bone makes the forehead flatter and more upright than an ellipsoid.
    forehead = _ellipsoid(x, y, z, (0.0, 0.045, 0.034), (0.067, 0.06, 0.064))
    # The parietal bones make the top of the head broad, not egg-pointed.
    parietal = _ellipsoid(x, y, z, (0.0, 0.05, -0.02), (0.07, 0.064, 0.08))
    return _smin(_smin(vault, forehead, 0.02), parietal, 0.02)


def _arch(x, z, radius=0.035):
    """Bend z round the dental arch, so the mouth's corners sit back in the cheeks."""
    return z + x * x / (2.0 * radius)


def _lower_face(x, y, z):
    face = _ellipsoid(x, y, _arch(x, z, 0.09), (0.0, -0.04, 0.024), (0.06, 0.072, 0.077))
    # The mandible: its lower edge is the jaw line, its cross-section an egg,
    # wide at the angles of the jaw below the ears and narrow at the chin.
    taper = 1.0 + 0.35 * np.clip((0.03 - z) / 0.08, -0.6, 1.0)
    mandible = _ellipsoid(x / taper, y, z, (0.0, -0.078, 0.012), (0.045, 0.032, 0.074))
    chin = _ellipsoid(x, y, z, (0.0, -0.099, 0.082), (0.019, 0.0135, 0.016))
    d = _smin(face, mandible, 0.015)
    return _smin(d, chin, 0.016)


def _neck(x, y, z):
    # A tall ellipsoid whose equator is the open end: the neck narrows a little going
    # up, and its top is buried smoothly in the head (a flat cap would leave a crease).
    # It leans forward going up, as the cervical spine does.
    sheared_z = z - NECK_LEAN * (y - NECK_END_Y)
    return _ellipsoid(x, y, sheared_z, (0.0, NECK_END_Y, NECK_CENTRE_Z), (NECK_RADII[0], 0.22, NECK_RADII[1]))


def _midface(x, y, z):
    # The broad front of the face between the temples: eyes, cheeks and the upper
    # jaw sit on it instead of on the narrow front of the cranium.
    return _ellipsoid(x, y, z, (0.0, -0.008, 0.03), (0.066, 0.045, 0.06))


def _brow_ridge(x, y, z):
    return _ellipsoid(x, y, _arch(x, z, 0.07), (0.0, 0.027, 0.081), (0.05, 0.012, 0.016))


def _cheekbones(x, y, z):
    return _ellipsoid(np.abs(x), y, z, (0.047, -0.012, 0.055), (0.02, 0.011, 0.02))


def _cheeks(x, y, z):
    # The soft fullness between the cheekbone, the nose and the jaw.
    return _ellipsoid(np.abs(x), y, z, (0.036, -0.04, 0.06), (0.023, 0.026, 0.025))


def _eye_sockets(x, y, z):
    return _ellipsoid(np.abs(x), y, z, (0.032, 0.012, 0.097), (0.018, 0.0125, 0.013))


def _closed_eyelids(x, y, z):
    # The lids take the shape of the eyeball beneath them.
    return _ellipsoid(np.abs(x), y, z, (0.032, 0.009, 0.0745), (0.016, 0.0115, 0.012))


def _nose(x, y, z):
    ax = np.abs(x)
    bridge = _tapered_capsule(x, y, z, (0.0, 0.006, 0.088), (0.0, -0.030, 0.112), 0.0055, 0.0085)
    tip = _ellipsoid(x, y, z, (0.0, -0.033, 0.111), (0.0095, 0.0095, 0.0095))
    wings = _ellipsoid(ax, y, z, (0.012, -0.039, 0.097), (0.0075, 0.0068, 0.0085))
    # The nose is a wedge, not a tube: its sides slope down into the cheeks.
    base = _ellipsoid(x, y, z, (0.0, -0.022, 0.094), (0.0125, 0.024, 0.012))
    d = _smin(_smin(_smin(bridge, tip, 0.006), base, 0.006), wings, 0.006)
    return _smax(d, -_nostril_holes(x, y, z), 0.002)


def _nostril_holes(x, y, z):
    return _ellipsoid(np.abs(x), y, z, (0.0068, -0.0465, 0.103), (0.0038, 0.0028, 0.0058))


def _lips(x, y, z):
    zb = _arch(x, z)
    upper = _ellipsoid(x, y, zb, (0.0, -0.0615, 0.0945), (0.026, 0.0055, 0.008))
    lower = _ellipsoid(x, y, zb, (0.0, -0.0738, 0.0915), (0.0225, 0.0065, 0.0086))
    return _smin(upper, lower, 0.002)  # a small fillet leaves the line where the lips meet


def _face_features(d, x, y, z):
    """Add the face's features to the base distance ``d`` (all arrays of one shape)."""
    d = _smin(d, _brow_ridge(x, y, z), 0.015)
    d = _smin(d, _cheekbones(x, y, z), 0.015)
    d = _smin(d, _cheeks(x, y, z), 0.02)
    d = _smax(d, -_eye_sockets(x, y, z), 0.01)
    d = _smin(d, _closed_eyelids(x, y, z), 0.006)
    d = _smin(d, _nose(x, y, z), 0.008)
    return _smin(d, _lips(x, y, z), 0.01)


def head_sdf(x, y, z):
    """Signed distance (metres, negative inside) to the head without its ears."""
    shape = np.shape(x)
    x, y, z = (np.asarray(c, np.float64).ravel() for c in (x, y, z))
    d = _smin(_cranium(x, y, z), _lower_face(x, y, z), 0.02)
    d = _smin(d, _neck(x, y, z), 0.018)
    d = _smin(d, _midface(x, y, z), 0.02)
    # The face's features lie in front (z > 0.035 on their surfaces) and blend over at
    # most 0.02 m, so on and near the skin elsewhere they change nothing (tested to the
    # last bit within 3 mm of the surface): evaluate them only in the box in front.
    front = np.flatnonzero((z > -0.01) & (y > -0.13) & (y < 0.08) & (np.abs(x) < 0.1))
    if front.size:
        d[front] = _face_features(d[front], x[front], y[front], z[front])
    return d.reshape(shape)


def head_sdf_normal(p: np.ndarray, h: float = 2e-4) -> np.ndarray:
    """Unit outward normals of the SDF at (N, 3) points, by central differences."""
    x, y, z = p[:, 0], p[:, 1], p[:, 2]
    g = np.stack(
        [
            head_sdf(x + h, y, z) - head_sdf(x - h, y, z),
            head_sdf(x, y + h, z) - head_sdf(x, y - h, z),
            head_sdf(x, y, z + h) - head_sdf(x, y, z - h),
        ],
        axis=1,
    )
    return g / np.maximum(np.linalg.norm(g, axis=1, keepdims=True), 1e-20)


# --- the head's parameterisation: (u, v) -> ray -> surface point ---


def _warp_table(lo, hi, density, samples=4097):
    """A monotonic map t in [0, 1] -> angle in [lo, hi], with ``density(angle)`` rows per radian."""
    angle = np.linspace(lo, hi, samples)
    w = density(angle)
    cum = np.concatenate([[0.0], np.cumsum(0.5 * (w[1:] + w[:-1]) * np.diff(angle))])
    return cum / cum[-1], angle


# Face-forward density: about 4x the back's at the front, 1x behind the ears.
_THETA_TABLE = _warp_table(-np.pi, np.pi, lambda t: 0.5 + 1.7 * np.exp(-((t / 0.95) ** 2)))
# Denser from the brow to the chin, where the features are.
_PHI_TABLE = _warp_table(
    0.0, LOWEST_POLAR, lambda p: 0.55 + 1.2 * np.exp(-(((p - np.radians(106.0)) / np.radians(36.0)) ** 4))
)


def longitude(u):
    """Azimuth of texture column u (radians; 0 = the face, +-pi = the seam at the back)."""
    return np.interp(u, *_THETA_TABLE)


def polar(v):
    """Polar angle from +Y of head row v in [0, 1] (0 = the crown)."""
    return np.interp(v, *_PHI_TABLE)


def _neck_reach(theta):
    """Horizontal distance from the rays' axis to the neck's side, in direction theta."""
    s, c = np.sin(theta), np.cos(theta)
    ax, az = NECK_RADII
    dz0 = RAY_ORIGIN[2] - NECK_CENTRE_Z
    qa = (s / ax) ** 2 + (c / az) ** 2
    qb = 2.0 * dz0 * c / az**2
    qc = (dz0 / az) ** 2 - 1.0
    return (-qb + np.sqrt(qb * qb - 4.0 * qa * qc)) / (2.0 * qa)


def head_rays(u, v):
    """Ray origins and unit directions (both (..., 3)) for head parameters u, v in [0, 1]."""
    u, v = np.broadcast_arrays(np.asarray(u, np.float64), np.asarray(v, np.float64))
    theta, phi = longitude(u), polar(v)
    sp = np.sin(phi)
    direction = np.stack([sp * np.sin(theta), np.cos(phi), sp * np.cos(theta)], axis=-1)
    # The slide is sized so the last row lands exactly on the neck's open end.
    slide_total = RAY_ORIGIN[1] - NECK_END_Y - _neck_reach(theta) / np.tan(np.pi - LOWEST_POLAR)
    t = np.clip((v - SLIDE_START_V) / (1.0 - SLIDE_START_V), 0.0, 1.0)
    origin = np.zeros(u.shape + (3,))
    origin[..., 0] = RAY_ORIGIN[0]
    origin[..., 1] = RAY_ORIGIN[1] - slide_total * t * t  # starts gently: no kink in the rows
    origin[..., 2] = RAY_ORIGIN[2]
    return origin, direction


def head_surface(u, v, iterations: int = 10) -> np.ndarray:
    """Surface points (..., 3) of head parameters u, v: where each ray crosses the SDF.

    Every ray's crossing lies between RAY_NEAR and RAY_FAR of its start, and the
    head is star-shaped along the rays (marching them densely finds one crossing
    each, bar four grazing rays in 41,000 beside the nose's tip), so the bracket
    holds one root; the Illinois variant of regula falsi reaches it to a few
    hundredths of a millimetre in a dozen SDF evaluations (bisection needs ~20).
    """
    origin, direction = head_rays(u, v)
    shape = origin.shape[:-1]
    o, d = origin.reshape(-1, 3), direction.reshape(-1, 3)

    def f(r):
        p = o + d * r[:, None]
        return head_sdf(p[:, 0], p[:, 1], p[:, 2])

    lo, hi = np.full(len(o), RAY_NEAR), np.full(len(o), RAY_FAR)
    flo, fhi = f(lo), f(hi)
    last = np.zeros(len(o), np.int8)
    r = lo
    for _ in range(iterations):
        r = (lo * fhi - hi * flo) / (fhi - flo)
        fr = f(r)
        out = fr > 0.0
        # Illinois: halve the stale end's value so that end moves too.
        flo = np.where(out & (last == 1), 0.5 * flo, flo)
        fhi = np.where(~out & (last == -1), 0.5 * fhi, fhi)
        hi, fhi = np.where(out, r, hi), np.where(out, fr, fhi)
        lo, flo = np.where(out, lo, r), np.where(out, flo, fr)
        last = np.where(out, 1, -1).astype(np.int8)
    return (o + d * r[:, None]).reshape(shape + (3,))


# --- the ears: closed thin shells, one per side ---


@dataclass(frozen=True)
class EarFrame:
    """Where an ear sits: its root on the head and its local axes (back, up, lateral)."""

    side: int  # +1 the ear on +X, -1 the ear on -X
    root: np.ndarray
    back: np.ndarray
    up: np.ndarray
    lateral: np.ndarray


@functools.lru_cache(maxsize=2)
def ear_frame(side: int) -> EarFrame:
    """The frame of the ear on side +1 (+X) or -1 (-X); the two are mirror images."""
    # The root is where the ear canal meets the side of the head: the SDF's sign
    # change along +X at the canal's height, found on a 0.1 mm grid and interpolated.
    y, z = -0.008, -0.015
    xs = np.linspace(0.03, 0.12, 901)
    d = head_sdf(xs, np.full_like(xs, y), np.full_like(xs, z))
    k = int(np.argmax(d > 0.0))
    x_root = xs[k - 1] + (xs[k] - xs[k - 1]) * d[k - 1] / (d[k - 1] - d[k])
    # Ears stand out backwards ~22 degrees from the head and lean back ~14 degrees.
    beta, tilt = np.radians(22.0), np.radians(14.0)
    lateral = np.array([np.cos(beta), 0.0, np.sin(beta)])
    up = np.array([0.0, np.cos(tilt), -np.sin(tilt)])
    up = up - lateral * (up @ lateral)
    up /= np.linalg.norm(up)
    back = np.cross(up, lateral)
    root = np.array([x_root, y, z])
    if side < 0:
        mirror = np.array([-1.0, 1.0, 1.0])
        root, back, up, lateral = root * mirror, back * mirror, up * mirror, lateral * mirror
    return EarFrame(side, root, back, up, lateral)


def _gauss(t):
    return np.exp(-t * t)


def _ear_outline(alpha, rho):
    """Back/up offsets (metres, from the ear canal) of a point at fraction rho of the way to the rim."""
    sa, ca = np.sin(alpha), np.cos(alpha)
    lobe = np.clip((-ca - 0.45) / 0.55, 0.0, 1.0) ** 2  # the soft bottom of the ear
    front = np.clip(-sa, 0.0, 1.0)  # the edge that joins the face
    top_back = np.clip(0.7 * ca + 0.7 * sa, 0.0, 1.0)  # the broad upper-back curve of the helix
    half_width = 0.0178 * (1.0 - 0.22 * front) * (1.0 - 0.32 * lobe) * (1.0 + 0.14 * top_back)
    back = 0.0095 + rho * half_width * sa
    up = 0.002 + rho * (0.031 - 0.002 * lobe) * ca
    return back, up, lobe, front, top_back


def ear_local(alpha, psi) -> dict[str, np.ndarray]:
    """Ear-local coordinates and feature weights for shell parameters.

    ``alpha`` goes round the rim (0 = top, pi/2 = back edge, pi = lobe, 3pi/2 =
    front edge); ``psi`` from the lateral pole (0, in the concha) through the rim
    (pi/2) to the medial pole (pi). The lateral face is a height field over the
    outline; the shell is that face, a thickness behind it, and a rounded rim.
    Returns back/up/lateral offsets in metres plus what the maps reuse: rho,
    facing (cos psi) and the features' weights in [0, 1].
    """
    alpha, psi = np.broadcast_arrays(np.asarray(alpha, np.float64), np.asarray(psi, np.float64))
    rho, facing = np.clip(np.sin(psi), 0.0, 1.0), np.cos(psi)  # rho: 0 centre .. 1 rim; facing > 0 laterally
    back, up, lobe, front, top_back = _ear_outline(alpha, rho)
    upper = np.clip(np.cos(alpha) + 0.35, 0.0, 1.0)  # above the concha, where the antihelix runs
    # The flap stands out from the head more at its back and top than where it joins the face.
    stand = 0.0035 + 0.0135 * rho**1.5 * (0.35 + 0.65 * np.clip(np.sin(alpha) + 0.55, 0.0, 1.0)) * (1.0 - 0.3 * lobe)
    # Relief of the lateral face, each a ridge or a groove at a fraction of the way to the rim.
    helix = _gauss((rho - 0.93) / 0.07) * (1.0 - lobe) * (1.0 - 0.8 * front)
    scapha = _gauss((rho - 0.76) / 0.07) * upper * (1.0 - front)
    antihelix = _gauss((rho - 0.56) / 0.1) * upper * (1.0 - lobe) * (1.0 - 0.7 * front)
    concha = _gauss(np.hypot((back - 0.0045) / 0.0105, (up + 0.0015) / 0.0125))  # the bowl by the canal
    tragus = _gauss(np.hypot((back + 0.0015) / 0.0045, (up + 0.004) / 0.006))  # the flap over the canal
    antitragus = _gauss(np.hypot((back - 0.009) / 0.005, (up + 0.014) / 0.004))
    height = stand + 0.0036 * helix - 0.0028 * scapha + 0.0042 * antihelix - 0.0075 * concha
    height += 0.0045 * tragus + 0.0025 * antitragus
    half_thick = 0.0011 + 0.0018 * lobe + 0.0014 * helix
    # The medial side near the canal is buried in the head: the ear is joined there.
    sink = 0.010 * np.clip(1.0 - rho * 1.15, 0.0, 1.0) * (1.0 - 0.6 * top_back)
    lateral = height - half_thick + half_thick * facing - sink * np.clip(-facing, 0.0, 1.0)
    return {
        "back": back,
        "up": up,
        "lateral": lateral,
        "rho": rho,
        "facing": facing,
        "helix": helix,
        "scapha": scapha,
        "antihelix": antihelix,
        "concha": concha,
        "tragus": tragus,
        "lobe": lobe,
        "front": front,
    }


# Shell rows: dense on the lateral face towards the rolled rim, few on the hidden medial side.
_EAR_RHO_LATERAL = np.array([0.0, 0.15, 0.3, 0.43, 0.55, 0.65, 0.74, 0.815, 0.875, 0.925, 0.963, 0.99])
_EAR_PSI_ROWS = np.concatenate(
    [np.arcsin(_EAR_RHO_LATERAL), [0.5 * np.pi], 0.5 * np.pi + np.array([0.3, 0.75, 1.15, 0.5 * np.pi])]
)
EAR_ROWS = len(_EAR_PSI_ROWS)


def ear_psi(t):
    """Shell parameter psi of row parameter t in [0, 1] (the island's v), piecewise linear in the rows."""
    return np.interp(t, np.linspace(0.0, 1.0, EAR_ROWS), _EAR_PSI_ROWS)


def ear_surface(frame: EarFrame, alpha, psi, local: dict | None = None) -> np.ndarray:
    """Points (..., 3) of the ear shell; pass ``local`` if ear_local was already evaluated."""
    if local is None:
        local = ear_local(alpha, psi)
    return (
        frame.root
        + local["back"][..., None] * frame.back
        + local["up"][..., None] * frame.up
        + local["lateral"][..., None] * frame.lateral
    )
