"""The default head's maps, painted in texture space from the point under each texel.

Every texel knows the 3D point of skin it covers: on the head's island from the
ray parameterisation the mesh is built with (sampled on a grid twice as fine as
the mesh and interpolated), on an ear's island from the ear shell's formula.
Each map is then a function of that point and its normal:

* regions (lips, nose, eyelids, brows, T-zone, cheeks, beard shadow) are soft
  masks in metres around the same primitives and landmarks the geometry uses,
  so the red of the lips sits exactly on the lips' bulge;
* fine detail (pores, mottling, sweat beads, brow hairs) comes from 2D noise
  tiles projected along the three axes and blended by the normal (triplanar),
  so it keeps its size on the skin however much the UVs stretch, and is
  continuous across UV seams;
* ambient occlusion is sampled from the signed-distance function along the
  normal, plus the creases too fine for it (eyelid slit, mouth line, ear folds);
* the expressions' folds (a second normal map, made from their relief as the
  ``normal`` map is from the height) and their wrinkle and blood region masks
  come from default_head_wrinkles.

Texels outside the islands take the values of the nearest island edge (their
parameters are clamped), so mip-mapping does not bleed background into skin.
All noise has fixed seeds: the maps are identical on every call.
"""

from __future__ import annotations

import numpy as np

from ..images import linear_to_srgb
from . import default_head_geometry as geo
from .default_head_wrinkles import expression_fields
from .maps import MAP_KINDS, MapImage

SOURCE = "procedural default head"
TILE_METRES = 0.256  # physical size of the noise tiles (the whole head fits in one)
HEIGHT_RANGE = 1.2e-3  # metres of relief between height-map values 0 and 1 (0.5 = the mesh surface)
# The normal maps steepen the relief's true slopes, as skin artists' maps do, so pores
# and lines read at a distance; the renderer also bumps by the height map itself.
BUMP_GAIN = 4.0
MAX_SLOPE = 1.5  # steepest detail slope in the normal maps (about 56 degrees)


# --- small helpers ---


def _smoothstep(e0, e1, x):
    t = np.clip((x - e0) / (e1 - e0), 0.0, 1.0)
    return t * t * (3.0 - 2.0 * t)


def _rgb(r, g, b):
    return np.array([r, g, b], np.float32)


def _blob(x, y, z, centre, radii):
    """A soft ellipsoidal region: 1 at its centre, ~0.02 at its radii."""
    q = ((x - centre[0]) / radii[0]) ** 2 + ((y - centre[1]) / radii[1]) ** 2 + ((z - centre[2]) / radii[2]) ** 2
    return np.exp(-4.0 * q)


def _bilinear(grid, rows, cols):
    """Sample a (R, C, K) grid at fractional (rows, cols) (clamped), giving (..., K)."""
    n_rows, n_cols = grid.shape[0], grid.shape[1]
    flat = grid.reshape(n_rows * n_cols, -1)
    rows, cols = np.clip(rows, 0.0, n_rows - 1), np.clip(cols, 0.0, n_cols - 1)
    r0 = np.minimum(rows.astype(np.int32), n_rows - 2)
    c0 = np.minimum(cols.astype(np.int32), n_cols - 2)
    fr, fc = (rows - r0).astype(np.float32)[:, None], (cols - c0).astype(np.float32)[:, None]
    i00 = r0 * n_cols + c0
    top = np.take(flat, i00, axis=0)
    top += (np.take(flat, i00 + 1, axis=0) - top) * fc
    bottom = np.take(flat, i00 + n_cols, axis=0)
    bottom += (np.take(flat, i00 + n_cols + 1, axis=0) - bottom) * fc
    return top + (bottom - top) * fr


def _wrapped_bilinear(tile, a, b):
    """Sample a periodic (N, N, K) tile at fractional pixel coordinates (a = column, b = row)."""
    n = tile.shape[0]
    flat = np.ascontiguousarray(tile).reshape(n * n, -1)
    # Shift to positive coordinates so truncation is floor; the shift is a whole number of tiles.
    a, b = a + 8 * n, b + 8 * n
    i0, j0 = a.astype(np.int32), b.astype(np.int32)
    fa, fb = (a - i0).astype(np.float32)[:, None], (b - j0).astype(np.float32)[:, None]
    i0, j0 = i0 % n, j0 % n
    i1, j1 = (i0 + 1) % n, ((j0 + 1) % n) * n
    j0 = j0 * n

    def at(index):
        return np.take(flat, index, axis=0)

    top = at(j0 + i0)
    top += (at(j0 + i1) - top) * fa
    bottom = at(j1 + i0)
    bottom += (at(j1 + i1) - bottom) * fa
    return top + (bottom - top) * fb


# --- where every texel lands on the skin ---


_HEAD_FIELDS = ("lips", "nose", "lids", "nostrils")  # SDFs of the features the maps outline
_EAR_FIELDS = ("helix", "scapha", "antihelix", "concha", "tragus", "lobe", "rho", "facing")
EAR_GRID_REFINE = 4  # the ears' feature grid is this many times finer than their mesh


class _Texels:
    """Per-texel 3D point, normal, metric and feature fields, flattened to (S*S,).

    Each island is sampled on a parameter grid finer than the mesh (where the
    SDF and the shell formulas are evaluated) and bilinearly interpolated to the
    texels, which is both fast and exact enough: the fields are smooth. The
    islands are rectangles of texels (the head's on top, the ears' side by side
    below it), each filled as one block.
    """

    def __init__(self, size: int, grid: np.ndarray):
        self.size = size
        centres = (np.arange(size) + 0.5) / size
        ear_top = min(geo.EAR_ISLANDS[1][1], geo.EAR_ISLANDS[-1][1])
        split = int(np.searchsorted(centres, 0.5 * (geo.HEAD_V_EXTENT + ear_top)))  # first ear row
        half = int(np.searchsorted(centres, 0.5))  # first column of the +X ear's island
        pos = np.empty((size, size, 3), np.float32)
        nrm = np.empty((size, size, 3), np.float32)
        ao = np.empty((size, size), np.float32)
        fields = {k: np.ones((size, size), np.float32) for k in _HEAD_FIELDS}
        ear = {k: np.zeros((size, size), np.float32) for k in _EAR_FIELDS}
        island = np.empty((size, size), np.int8)

        def fill(block, feature_grid, rows, cols, names, into):
            rr, cc = np.meshgrid(rows, cols, indexing="ij")
            sampled = _bilinear(feature_grid, rr.ravel(), cc.ravel()).reshape(len(rows), len(cols), -1)
            pos[block], nrm[block], ao[block] = sampled[:, :, 0:3], sampled[:, :, 3:6], sampled[:, :, -1]
            for k, name in enumerate(names):
                into[name][block] = sampled[:, :, 6 + k]

        # The head: rows by latitude v, columns by longitude u (the whole width).
        head = _head_grid(grid)
        rows = np.clip(centres[:split] / geo.HEAD_V_EXTENT, 0.0, 1.0) * (head.shape[0] - 1)
        fill(np.s_[:split], head, rows, centres * (head.shape[1] - 1), _HEAD_FIELDS, fields)
        island[:split] = 0
        for side, columns in ((+1, slice(half, size)), (-1, slice(0, half))):
            u0, v0, u1, v1 = geo.EAR_ISLANDS[side]
            s = np.clip((centres[columns] - u0) / (u1 - u0), 0.0, 1.0)
            if side > 0:
                s = 1.0 - s  # the +X island runs backwards (see ear_island_uv)
            t = np.clip((centres[split:] - v0) / (v1 - v0), 0.0, 1.0)
            shell = _ear_grid(side)
            fill(np.s_[split:, columns], shell, t * (shell.shape[0] - 1), s * (shell.shape[1] - 1), _EAR_FIELDS, ear)
            island[split:, columns] = side

        n = size * size
        self.island = island.ravel()
        self.pos = pos.reshape(n, 3)
        self.x, self.y, self.z = (np.ascontiguousarray(pos[:, :, k]).ravel() for k in range(3))
        nx, ny, nz = (np.ascontiguousarray(nrm[:, :, k]).ravel() for k in range(3))
        length = np.maximum(np.sqrt(nx * nx + ny * ny + nz * nz), 1e-20)
        self.nx, self.ny, self.nz = nx / length, ny / length, nz / length
        self.nrm = np.stack([self.nx, self.ny, self.nz], axis=1)
        self.ax = np.abs(self.x)
        self.ao = ao.ravel()
        self.fields = {k: f.ravel() for k, f in fields.items()}
        self.ear = {k: f.ravel() for k, f in ear.items()}
        # Metres of skin per texel along u and along v, for true slopes in the normal map.
        self.metric_u = np.maximum(np.linalg.norm(np.gradient(pos, axis=1), axis=2), 2e-5).ravel()
        self.metric_v = np.maximum(np.linalg.norm(np.gradient(pos, axis=0), axis=2), 2e-5).ravel()

    def image(self, values):
        """(S*S, C) or (S*S,) values to an (S, S, C) image."""
        return np.asarray(values).reshape(self.size, self.size, -1)


class _Subset:
    """The texels at ``index``, with the attributes region painters read."""

    def __init__(self, t: _Texels, index: np.ndarray):
        self.index = index
        self.island = t.island[index]
        self.x, self.y, self.z, self.ax = t.x[index], t.y[index], t.z[index], t.ax[index]
        self.nrm = t.nrm[index]
        self.fields = {k: f[index] for k, f in t.fields.items()}


def _unit(v):
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-20)


def _head_grid(grid: np.ndarray) -> np.ndarray:
    """(rows, columns, 11) float32 feature grid of the head: position, normal, SDF fields, occlusion."""
    # Normals from the surface's own tangents (d/dv goes down, d/du round to the left).
    dgv = np.gradient(grid, axis=0)
    dgu = np.gradient(grid, axis=1)
    dgu[:, 0] = dgu[:, -1] = 0.5 * (grid[:, 1] - grid[:, -2])  # across the seam
    normals = _unit(np.cross(dgv, dgu))
    normals[0] = [0.0, 1.0, 0.0]  # the crown
    # Occlusion varies slowly: sample it on every other grid point and interpolate.
    coarse = grid[::2, ::2]
    ao = _sdf_occlusion(coarse.reshape(-1, 3), normals[::2, ::2].reshape(-1, 3)).reshape(coarse.shape[:2] + (1,))
    rows, cols = np.meshgrid(np.arange(grid.shape[0]) / 2.0, np.arange(grid.shape[1]) / 2.0, indexing="ij")
    ao = _bilinear(ao.astype(np.float32), rows.ravel(), cols.ravel())[:, 0]
    x, y, z = grid.reshape(-1, 3).T
    outlined = (geo._lips, geo._nose, geo._closed_eyelids, geo._nostril_holes)  # in _HEAD_FIELDS' order
    sdfs = np.stack([feature(x, y, z) for feature in outlined], axis=-1)
    layers = [grid, normals, sdfs.reshape(grid.shape[:2] + (-1,)), ao.reshape(grid.shape[:2] + (1,))]
    return np.concatenate(layers, axis=2).astype(np.float32)


def _ear_grid(side: int) -> np.ndarray:
    """(rows, columns, 15) float32 feature grid of an ear: position, normal, feature weights, occlusion."""
    frame = geo.ear_frame(side)
    alpha = np.linspace(0.0, 2.0 * np.pi, geo.EAR_COLUMNS * EAR_GRID_REFINE + 1)
    t = np.linspace(0.0, 1.0, (geo.EAR_ROWS - 1) * EAR_GRID_REFINE + 1)
    aa, tt = np.meshgrid(alpha, t)
    psi = geo.ear_psi(tt)
    local = geo.ear_local(aa, psi)
    pos = geo.ear_surface(frame, aa, psi, local)
    d_alpha = np.gradient(pos, axis=1)
    d_alpha[:, 0] = d_alpha[:, -1] = 0.5 * (pos[:, 1] - pos[:, -2])  # across the seam
    normals = np.cross(d_alpha, np.gradient(pos, axis=0))
    # One orientation for the whole shell, read where it is unambiguous (mid-way out on the lateral face).
    j = len(t) // 5
    normals *= np.sign((normals[j] @ frame.lateral).sum())
    poles = np.linalg.norm(normals, axis=2) < 1e-14
    normals = _unit(normals)
    normals[poles & (local["facing"] > 0)] = frame.lateral
    normals[poles & (local["facing"] <= 0)] = -frame.lateral
    fields = np.stack([local[k] for k in _EAR_FIELDS] + [_ear_occlusion(local)], axis=-1)
    return np.concatenate([pos, normals, fields], axis=2).astype(np.float32)


def _sdf_occlusion(points, normals):
    """Ambient occlusion from the SDF: how much closer the surface is than the step along the normal."""
    occlusion = np.zeros(len(points))
    weight = 1.0
    for step in (0.003, 0.007, 0.012, 0.019, 0.028):
        p = points + normals * step
        d = geo.head_sdf(p[:, 0], p[:, 1], p[:, 2])
        occlusion += weight * np.clip(step - d, 0.0, None) / step
        weight *= 0.8
    return np.clip(1.0 - 0.34 * occlusion, 0.0, 1.0)


def _ear_occlusion(local):
    lateral = np.clip(local["facing"], 0.0, 1.0) > 0.0
    ao = 1.0 - 0.55 * local["concha"] * lateral - 0.35 * local["scapha"] * lateral
    # Under the rolled rim, and the medial side where it faces the head.
    under_rim = np.exp(-(((local["rho"] - 0.84) / 0.06) ** 2)) * lateral * (1.0 - local["lobe"])
    medial = np.clip(-local["facing"], 0.0, 1.0) * np.clip(1.2 - local["rho"], 0.0, 1.0)
    ao -= 0.25 * under_rim + 0.55 * medial
    return np.clip(ao, 0.05, 1.0)


# --- noise: periodic tiles, projected along the three axes ---

_PORES, _FINE, _COARSE, _HAIRS, _BEADS = range(5)


def _noise_tile(size: int, seed: int = 1729) -> np.ndarray:
    """(N, N, 5) periodic noise over TILE_METRES: pores, fine and coarse mottling, hairs, beads.

    The first four are white noise filtered in the frequency domain (so the tile
    wraps seamlessly), scaled to unit deviation; wavelengths are in metres, so
    details keep their size on the skin whatever ``size`` is.
    """
    n = size
    rng = np.random.default_rng(seed)
    fy = np.fft.fftfreq(n)[:, None] * n / TILE_METRES  # cycles per metre
    fx = np.fft.rfftfreq(n)[None, :] * n / TILE_METRES
    f = np.hypot(fx, fy) + 1e-9

    def band(wavelength, octaves=0.6):  # log-normal band round one wavelength
        return np.exp(-0.5 * (np.log2(f * wavelength) / octaves) ** 2)

    # Hairs: long along the brows' lie (lateral and a little up), thin across it.
    c, s = np.cos(np.radians(12.0)), np.sin(np.radians(12.0))
    along, across = fx * c + fy * s, -fx * s + fy * c
    hairs = np.exp(-0.5 * ((along * 0.006) ** 2 + (across * 0.0005 - 1.0) ** 2 / 0.25))
    hairs += np.exp(-0.5 * ((along * 0.006) ** 2 + (across * 0.0005 + 1.0) ** 2 / 0.25))
    # The three isotropic bands barely overlap, so they can share one white noise.
    white = np.fft.rfft2(rng.standard_normal((n, n), dtype=np.float32))
    strokes = np.fft.rfft2(rng.standard_normal((n, n), dtype=np.float32))
    filters = ((white, band(0.0009)), (white, band(0.004, 0.8)), (white, band(0.018, 1.0)), (strokes, hairs))
    tile = np.empty((n, n, 5), np.float32)
    for k, (spectrum, gain) in enumerate(filters):
        layer = np.fft.irfft2(spectrum * gain.astype(np.float32), s=(n, n))
        tile[:, :, k] = layer / max(float(layer.std()), 1e-12)
    tile[:, :, _BEADS] = _bead_tile(n, rng)
    return tile


def _bead_tile(n: int, rng) -> np.ndarray:
    """Sweat beads: small round domes of random size, scattered sparsely (mostly 0)."""
    from scipy import ndimage

    px = TILE_METRES / n
    out = np.zeros((n, n), np.float32)
    # (bead radius in metres, beads per square metre): many small beads, a few larger ones.
    for radius, density in ((0.00035, 4e4), (0.0006, 1.2e4), (0.001, 2.5e3)):
        count = int(density * TILE_METRES**2)
        impulses = np.zeros((n, n), np.float32)
        ij = rng.integers(0, n, size=(count, 2))
        impulses[ij[:, 0], ij[:, 1]] = rng.uniform(0.6, 1.0, count)
        sigma = max(radius / px, 0.5)
        blurred = ndimage.gaussian_filter(impulses, sigma, mode="wrap") * (2.0 * np.pi * sigma * sigma)
        out = np.maximum(out, np.sqrt(_smoothstep(0.2, 0.75, blurred)))
    return out


def _triplanar(tile: np.ndarray, t: _Texels) -> tuple[np.ndarray, np.ndarray]:
    """Sample the tile on the skin: three axis projections blended by the normal.

    Returns the noise channels blended softly and renormalised to unit deviation
    (a blend of independent noises is weaker than each), (S*S, 3), and the bead
    channel blended sharply without renormalising, so beads stay whole, (S*S,).
    """
    n = tile.shape[0]
    scale = n / TILE_METRES
    squares = [np.square(c) for c in (t.nx, t.ny, t.nz)]
    soft = [q * q for q in squares]
    sharp = [w * w * w for w in soft]
    soft_sum, sharp_sum = soft[0] + soft[1] + soft[2], sharp[0] + sharp[1] + sharp[2]
    soft = [w / soft_sum for w in soft]
    sharp = [w / sharp_sum for w in sharp]
    channels = np.ascontiguousarray(tile[:, :, [_PORES, _FINE, _COARSE, _BEADS]])
    noise = np.zeros((len(t.pos), 3), np.float32)
    beads = np.zeros(len(t.pos), np.float32)
    energy = np.zeros(len(t.pos), np.float32)
    # Project along x onto (z, y), along y onto (x, z), along z onto (x, y); offsets decorrelate them.
    coords = (t.x, t.y, t.z)
    for axis, (a, b), offset in ((0, (2, 1), 0.37), (1, (0, 2), 0.71), (2, (0, 1), 0.13)):
        used = np.flatnonzero(soft[axis] > 1e-3)  # skip the texels this projection barely touches
        w_soft, w_sharp = soft[axis][used], sharp[axis][used]
        cols, rows = coords[a][used] * scale + offset * n, -coords[b][used] * scale + offset * n
        sample = _wrapped_bilinear(channels, cols, rows)
        noise[used] += sample[:, :3] * w_soft[:, None]
        beads[used] += sample[:, 3] * w_sharp
        energy[used] += w_soft * w_soft
    return noise / np.sqrt(np.maximum(energy, 1e-12))[:, None], beads


def _front_projection(tile: np.ndarray, f, channel: int) -> np.ndarray:
    """One channel projected along z only: for features that face forward (the brows' hairs)."""
    n = tile.shape[0]
    scale = n / TILE_METRES
    layer = np.ascontiguousarray(tile[:, :, channel : channel + 1])
    return _wrapped_bilinear(layer, f.x * scale + 0.13 * n, -f.y * scale + 0.13 * n)[:, 0]


def _fade_unresolvable(noise: np.ndarray, t: _Texels) -> None:
    """Fade each band where texels are too big for it (the neck's rows, the back of the head).

    Sampling 0.9 mm pores with 2 mm texels would alias into streaks; a texel has to
    be at most half the band's wavelength, so the band fades out over that range.
    """
    texel = np.maximum(t.metric_u, t.metric_v)
    noise[:, _PORES] *= _smoothstep(0.0009, 0.00055, texel)
    noise[:, _FINE] *= _smoothstep(0.004, 0.0022, texel)


# --- regions of the face, as soft masks (all (S*S,) in [0, 1]) ---


def _lip_regions(t, front):
    lips = _smoothstep(0.0024, 0.0009, t.fields["lips"]) * front
    # Where the lips meet: the crease between the two lip primitives.
    corner_fade = _smoothstep(0.028, 0.019, t.ax)
    turn_up = 0.0018 * (t.ax / 0.02) ** 2  # the corners of the mouth turn up a little
    mouth_line = np.exp(-(((t.y + 0.0672 - turn_up) / 0.0007) ** 2)) * corner_fade * front
    return lips, mouth_line


def _nose_regions(t, front):
    nose = _smoothstep(0.003, 0.0, t.fields["nose"]) * front
    soft = _smoothstep(0.007, 0.0, t.fields["nose"]) * front  # fading out over the cheeks, for the glow
    tip = _blob(t.x, t.y, t.z, (0.0, -0.033, 0.12), (0.011, 0.011, 0.014))
    wings = _blob(t.ax, t.y, t.z, (0.0135, -0.039, 0.1), (0.009, 0.008, 0.012))
    # Only their openings, which face down: from the front they hardly show.
    nostrils = _smoothstep(0.0, -0.0015, t.fields["nostrils"]) * _smoothstep(-0.2, -0.6, t.nrm[:, 1]) * (t.island == 0)
    return nose, soft, np.maximum(tip, wings) * soft, nostrils


def _eye_regions(t, front):
    lids = _smoothstep(0.0025, 0.0, t.fields["lids"]) * front
    lx = (t.ax - 0.032) / 0.016
    ly = (t.y - 0.009) / 0.0115
    span = _smoothstep(1.0, 0.8, np.abs(lx))
    # A closed eye's lash line sags in the middle; the lid crease follows the orbit above it.
    lash = np.exp(-(((ly - (-0.32 + 0.3 * lx * lx)) / 0.075) ** 2)) * span * front * (t.z > 0.06)
    crease = np.exp(-(((ly - (0.62 - 0.25 * lx * lx)) / 0.12) ** 2)) * span * front * (t.z > 0.06)
    return lids, lash, crease


def _brow_region(t, front, hairs):
    tb = (t.ax - 0.011) / 0.043  # 0 at the inner end of the brow, 1 at the outer
    centre = 0.0245 + 0.0075 * np.sin(np.pi * np.clip(tb, 0.0, 1.0) ** 0.75) - 0.002 * tb
    half = 0.0042 * (1.0 - 0.55 * np.clip(tb, 0.0, 1.0))
    band = np.exp(-(((t.y - centre) / half) ** 4)) * _smoothstep(-0.08, 0.1, tb) * _smoothstep(1.05, 0.8, tb)
    brow = band * front * (t.z > 0.05)
    return brow * (0.45 + 0.55 * _smoothstep(-0.8, 0.8, hairs))  # denser in the middle, hair by hair


def _beard_region(t, front):
    # Below a line from the sideburns down across the cheeks to the mouth's corners,
    # fading down the throat; not on the back of the neck.
    line = -0.047 + 0.55 * np.clip(t.ax - 0.03, 0.0, None)
    below = _smoothstep(line + 0.004, line - 0.008, t.y)
    moustache = _smoothstep(-0.045, -0.051, t.y) * _smoothstep(0.026, 0.018, t.ax)
    zone = np.maximum(below, moustache) * _smoothstep(-0.15, -0.125, t.y) * _smoothstep(-0.045, -0.0, t.z)
    return zone * (t.island == 0) * (0.35 + 0.65 * front)


def _wrinkle_lines(t, front):
    """Forehead furrows, frown lines and crow's feet, as groove depths in [0, 1]."""
    # Three or four furrows, wavy and of uneven depth, fading towards the temples.
    wave = t.y + 0.0015 * np.sin(t.x * 70.0) + 0.0009 * np.sin(t.x * 190.0 + 1.0)
    furrows = (0.5 + 0.5 * np.cos(2.0 * np.pi * (wave - 0.043) / 0.0072)) ** 8
    furrows *= 0.6 + 0.4 * np.sin(t.x * 110.0 + t.y * 300.0)
    furrows *= _smoothstep(0.038, 0.046, t.y) * _smoothstep(0.074, 0.062, t.y) * _smoothstep(0.045, 0.02, t.ax) * front
    frown = np.exp(-(((t.ax - 0.0045) / 0.0009) ** 2)) * _smoothstep(0.018, 0.024, t.y) * _smoothstep(0.04, 0.032, t.y)
    ang = np.arctan2(t.y - 0.006, t.ax - 0.05)
    r = np.hypot(t.y - 0.006, t.ax - 0.05)
    # Crow's feet fan out from the eye's outer corner, sideways only.
    fan = _smoothstep(1.1, 0.6, np.abs(ang))
    ring = _smoothstep(0.004, 0.008, r) * _smoothstep(0.016, 0.01, r)
    crows = (0.5 + 0.5 * np.cos(ang * 9.0 + 0.5)) ** 8 * fan * ring
    crows *= _smoothstep(0.03, 0.06, t.z) * (t.island == 0)
    return furrows + 0.7 * frown * front + 0.6 * crows


def _nasolabial_fold(t, front):
    """The fold from the nose's wing down past the mouth's corner."""
    a = np.array([0.021, -0.037])
    b = np.array([0.033, -0.076])
    ab = b - a
    s = np.clip(((t.ax - a[0]) * ab[0] + (t.y - a[1]) * ab[1]) / (ab @ ab), 0.0, 1.0)
    bow = 0.003 * np.sin(np.pi * s)  # it bows out towards the cheek
    d = np.hypot(t.ax - (a[0] + ab[0] * s + bow), t.y - (a[1] + ab[1] * s))
    return np.exp(-((d / 0.0022) ** 2)) * np.sin(np.pi * np.clip(s * 0.9 + 0.1, 0.0, 1.0)) * front


def _face_regions(f: _Subset, hairs: np.ndarray) -> dict[str, np.ndarray]:
    """The features of the face, painted on the texels in front of the ears only."""
    front = _smoothstep(0.0, 0.5, f.nrm[:, 2]) * (f.island == 0)
    lips, mouth_line = _lip_regions(f, front)
    nose, nose_soft, nose_glow, nostrils = _nose_regions(f, front)
    lids, lash, crease = _eye_regions(f, front)
    return {
        "lips": lips,
        "mouth_line": mouth_line,
        "nose": nose,
        "nose_soft": nose_soft,
        "nose_glow": nose_glow,
        "nostrils": nostrils,
        "lids": lids,
        "lash": lash,
        "crease": crease,
        "brows": _brow_region(f, front, hairs),
        "wrinkles": _wrinkle_lines(f, front),
        "nasolabial": _nasolabial_fold(f, front) * (1.0 - lips),
        "cheeks": _blob(f.ax, f.y, f.z, (0.043, -0.022, 0.075), (0.022, 0.02, 0.03)),
        "forehead": _blob(f.x, f.y, f.z, (0.0, 0.048, 0.092), (0.04, 0.036, 0.05)),
        "chin": _blob(f.x, f.y, f.z, (0.0, -0.1, 0.093), (0.024, 0.017, 0.03)),
    }


def _face_texels(t: _Texels) -> np.ndarray:
    """The texels in front of the ears, where the face's features are painted."""
    return np.flatnonzero((t.island == 0) & (t.z > 0.0) & (t.y > -0.13) & (t.y < 0.1))


def _regions(t: _Texels, tile: np.ndarray) -> dict[str, np.ndarray]:
    """Every region mask, (S*S,) each."""
    head = (t.island == 0).astype(np.float32)
    r = {"head": head, "ear": 1.0 - head, "front": _smoothstep(0.0, 0.5, t.nrm[:, 2]) * head}
    face = _face_texels(t)
    f = _Subset(t, face)
    for name, values in _face_regions(f, _front_projection(tile, f, _HAIRS)).items():
        r[name] = np.zeros(len(head), np.float32)
        r[name][face] = values
    r["beard"] = _beard_region(t, r["front"]) * (1.0 - r["lips"])
    r["tzone"] = np.maximum.reduce([r["forehead"], 0.9 * r["nose"], r["chin"], 0.8 * r["lids"]])
    return r


# --- the maps ---


def _height(t, r, noise):
    """Skin relief in metres (0 = the mesh surface): pores, fine lines, wrinkles, creases."""
    pore_density = 0.7 + 0.5 * np.maximum(r["nose"], r["cheeks"]) - 0.4 * r["lids"] - 0.5 * r["lips"]
    pits = _smoothstep(1.0, 2.4, noise[:, _PORES]) * pore_density
    h = -2.5e-5 * pits + 4e-6 * noise[:, _PORES] + 1.5e-6 * noise[:, _FINE]
    h -= 4e-5 * r["wrinkles"]
    h -= 3e-5 * r["nasolabial"]
    h -= 7e-5 * r["mouth_line"] + 6e-5 * r["lash"] + 3e-5 * r["crease"]
    lip_lines = (0.5 + 0.5 * np.cos(2.0 * np.pi * t.x / 0.0017 + 2.0 * noise[:, _FINE])) ** 6
    h -= 1.5e-5 * lip_lines * r["lips"]
    # The ears: a finer grain, no pits in the folds.
    h += r["ear"] * (4e-6 * noise[:, _FINE])
    return h


def _normals_from_height(t, height_img):
    """Tangent-space normals (S, S, 3) in [-1, 1] from a height image in metres.

    +X follows +u; +Y points up the image (towards smaller v), as the tangent
    frame's bitangent does; slopes are per metre of skin, using each texel's size.
    """
    mu = t.metric_u.reshape(height_img.shape)
    mv = t.metric_v.reshape(height_img.shape)
    d_col = 0.5 * (np.roll(height_img, -1, axis=1) - np.roll(height_img, 1, axis=1))
    d_row = np.gradient(height_img, axis=0)
    # Near the poles a texel spans almost no skin one way; cap the slopes so noise there stays noise.
    sx = np.clip(-BUMP_GAIN * d_col / mu, -MAX_SLOPE, MAX_SLOPE)
    sy = np.clip(BUMP_GAIN * d_row / mv, -MAX_SLOPE, MAX_SLOPE)
    n = np.stack([sx, sy, np.ones_like(height_img)], axis=-1)
    return n / np.linalg.norm(n, axis=-1, keepdims=True)


def _color(t, r, noise):
    """Linear albedo (S*S, 3)."""
    base = _rgb(0.52, 0.345, 0.27)
    c = base * (1.0 + 0.035 * noise[:, _COARSE] + 0.02 * noise[:, _FINE])[:, None]
    blotches = np.clip(noise[:, _COARSE] - 0.3, 0.0, None)  # blotchy redness, never grey
    c *= 1.0 + 0.05 * blotches[:, None] * _rgb(0.3, -0.6, -0.7)
    redness = 0.6 * r["cheeks"] + 0.4 * r["nose_glow"] + 0.4 * r["ear"] + 0.25 * r["chin"]
    c *= 1.0 + redness[:, None] * _rgb(0.05, -0.2, -0.18)
    c *= 1.0 + (0.5 * r["forehead"])[:, None] * _rgb(0.02, 0.03, 0.0)  # paler and yellower over bone
    c *= 1.0 - r["lids"][:, None] * _rgb(0.05, 0.11, 0.06)  # thin, slightly purple lid skin
    beard = r["beard"] * (0.75 + 0.25 * noise[:, _PORES])
    c = c * (1.0 - 0.17 * beard[:, None]) + beard[:, None] * _rgb(0.012, 0.018, 0.03)
    c *= 1.0 - 0.05 * _smoothstep(1.0, 2.4, noise[:, _PORES])[:, None]  # pores read a touch darker
    brow = _rgb(0.09, 0.055, 0.035)
    c += (brow - c) * (0.8 * r["brows"])[:, None]
    lip = _rgb(0.385, 0.14, 0.125) * (1.0 + 0.05 * noise[:, _FINE])[:, None]
    c += (lip - c) * r["lips"][:, None]
    c += (_rgb(0.04, 0.025, 0.02) - c) * (0.85 * r["lash"])[:, None]
    c *= 1.0 - (0.45 * r["mouth_line"] + 0.4 * r["nostrils"])[:, None]
    return np.clip(c, 0.0, 1.0)


def _saturated(color):
    """More saturated, redder albedo: the second colour map of the paper's Eq. 1."""
    luma = color @ _rgb(0.2126, 0.7152, 0.0722)
    out = luma[:, None] + 1.6 * (color - luma[:, None])
    return np.clip(out * _rgb(1.08, 0.9, 0.86), 0.0, 1.0)


def _oiliness(r, noise):
    """Oil on the skin: high on the T-zone (forehead, nose, chin) and the eyelids, low on the cheeks."""
    o = 0.24 + 0.32 * r["tzone"] - 0.08 * r["cheeks"] + 0.12 * r["lips"] - 0.04 * r["ear"]
    o *= 1.0 - 0.35 * _smoothstep(1.0, 2.4, noise[:, _PORES])  # less shine in the pits
    return np.clip(o + 0.03 * noise[:, _FINE], 0.0, 1.0)


def _roughness(r, noise):
    """Diffuse roughness: smooth moist lips and oily nose, rougher cheeks and stubble."""
    rough = 0.5 + 0.08 * r["cheeks"] - 0.2 * r["lips"] - 0.1 * r["nose"] + 0.05 * r["beard"]
    return np.clip(rough + 0.05 * noise[:, _FINE] + 0.03 * noise[:, _PORES], 0.0, 1.0)


def _occlusion(t, r):
    """The SDF's occlusion with the painted creases and the ears' shade on the head."""
    ao = t.ao * (1.0 - 0.6 * r["lash"] - 0.5 * r["mouth_line"] - 0.25 * r["nasolabial"] - 0.15 * r["crease"])
    ao *= 1.0 - 0.5 * r["nostrils"]
    # The ears are not in the SDF: the skin just behind and round each ear is in their shade.
    for side in (+1, -1):
        frame = geo.ear_frame(side)
        rel = t.pos - frame.root
        b, u = rel @ frame.back, rel @ frame.up
        shade = np.exp(-(((b - 0.014) / 0.014) ** 2 + ((u - 0.001) / 0.028) ** 2)) * r["head"] * (t.x * side > 0)
        ao *= 1.0 - 0.35 * shade
    return np.clip(ao, 0.0, 1.0)


def _sss_color(r, noise):
    """Linear colour of light scattered under the skin: redder where blood is close to the surface."""
    c = _rgb(0.80, 0.25, 0.15) * (1.0 + 0.04 * noise[:, _COARSE])[:, None]
    flush = np.maximum.reduce([r["lips"], r["ear"], 0.5 * r["nose_glow"], 0.6 * r["cheeks"]])
    c += (_rgb(0.86, 0.18, 0.11) - c) * flush[:, None]
    c += (_rgb(0.80, 0.31, 0.19) - c) * (0.6 * r["forehead"])[:, None]  # bone close beneath
    return np.clip(c, 0.0, 1.0)


def _ear_mask(t):
    """Where the ears are thin enough to glow: the flap and rim, less the thick concha and tragus."""
    e = t.ear
    thin = _smoothstep(0.3, 0.7, e["rho"]) * (1.0 - 0.75 * e["concha"]) * (1.0 - 0.6 * e["tragus"])
    return np.where(t.island != 0, np.clip(0.15 + 0.85 * thin, 0.0, 1.0), 0.0)


def _nose_mask(r):
    """The nose's tip and wings glow; the bony bridge much less."""
    return np.clip(r["nose_soft"] * (0.1 + 0.75 * np.clip(r["nose_glow"] * 1.3, 0.0, 1.0)), 0.0, 1.0)


def _perspiration(t, r, beads):
    """Sweat beads, most on the T-zone and upper lip: 0 almost everywhere, bright small domes."""
    upper_lip = _smoothstep(-0.05, -0.046, t.y) * _smoothstep(-0.04, -0.044, t.y) * r["front"]
    amount = 0.55 + 0.45 * np.maximum(r["tzone"], upper_lip)
    return beads * amount * (1.0 - r["lips"]) * (1.0 - r["lash"])


def _expression_maps(t: _Texels) -> dict[str, np.ndarray]:
    """The expressions' wrinkle normal map and the wrinkle and blood masks (default_head_wrinkles), in [0, 1]."""
    face = _face_texels(t)
    f = _Subset(t, face)
    relief, wrinkle, blood = expression_fields(f, _smoothstep(0.0, 0.5, f.nrm[:, 2]))
    height = np.zeros(len(t.pos), np.float32)
    masks = np.zeros((2, len(t.pos), 4), np.float32)
    height[face], masks[0, face], masks[1, face] = relief, wrinkle, blood
    normal = _normals_from_height(t, t.image(height)[:, :, 0])
    return {"wrinkles": normal * 0.5 + 0.5, "wrinkle-mask": t.image(masks[0]), "blood-mask": t.image(masks[1])}


# --- encoding ---


def _to_uint8(img):
    return np.clip(np.rint(img * 255.0), 0, 255).astype(np.uint8)


_SRGB_STEPS = 16384
_SRGB_LUT = _to_uint8(linear_to_srgb(np.linspace(0.0, 1.0, _SRGB_STEPS)))


def _srgb_uint8(linear):
    """Linear [0, 1] values to 8-bit sRGB through a fine table (the pow is the slow part)."""
    index = np.clip(np.rint(linear * (_SRGB_STEPS - 1)), 0, _SRGB_STEPS - 1).astype(np.int32)
    return _SRGB_LUT[index]


MESH_BAKED_KINDS = frozenset({"curvature"})  # baked from the finished mesh (default_head.build_default_head)


def paint_maps(texture_size: int, grid: np.ndarray) -> dict[str, MapImage]:
    """Every map kind for the default head at ``texture_size`` square, but those baked from its mesh."""
    from scipy import ndimage

    t = _Texels(texture_size, grid)
    tile = _noise_tile(texture_size)
    noise, beads = _triplanar(tile, t)
    _fade_unresolvable(noise, t)
    r = _regions(t, tile)

    height = t.image(_height(t, r, noise))[:, :, 0]
    normal = _normals_from_height(t, height)
    sigma = 3.5 * texture_size / 512.0
    smooth_height = ndimage.gaussian_filter(height, sigma, mode=("nearest", "wrap"))
    normal_blurred = _normals_from_height(t, smooth_height)
    color = _color(t, r, noise)

    encoded = {
        "color": _srgb_uint8(t.image(color)),
        "normal": normal * 0.5 + 0.5,
        "height": np.clip(0.5 + height / HEIGHT_RANGE, 0.0, 1.0)[:, :, None],
        "specular": t.image(_oiliness(r, noise)),
        "roughness": t.image(_roughness(r, noise)),
        "ao": t.image(_occlusion(t, r)),
        "sss": _srgb_uint8(t.image(_sss_color(r, noise))),
        "ear-mask": t.image(_ear_mask(t)),
        "nose-mask": t.image(_nose_mask(r)),
        "normal-blurred": normal_blurred * 0.5 + 0.5,
        "color-saturated": _srgb_uint8(t.image(_saturated(color))),
        "perspiration": t.image(_perspiration(t, r, beads)),
        **_expression_maps(t),
    }
    assert set(encoded) == set(MAP_KINDS) - MESH_BAKED_KINDS
    maps = {}
    for kind, spec in MAP_KINDS.items():
        if kind in MESH_BAKED_KINDS:
            continue
        data = encoded[kind] if encoded[kind].dtype == np.uint8 else _to_uint8(encoded[kind])
        maps[kind] = MapImage(kind, np.ascontiguousarray(data), spec.color_space, SOURCE)
    return maps
