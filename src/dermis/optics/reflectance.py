"""Total diffuse reflectance Rd of a semi-infinite medium: the models, and the exact value without a boundary.

Every function is dimensionless: Rd depends on the reduced albedo alpha' = sigma_s' / sigma_t' and the
relative index of refraction eta (inside over outside) alone. Rd is per unit power entering the medium
(the entering beam's specular reflection is not in it) and holds single scattering too.

* :func:`dipole_rd`: the classical dipole [Jensen et al. 2001, Jensen & Buhler 2002 Eq. 5], with the
  boundary's diffuse reflectance from Egan & Hilgeman's polynomial, as Jensen uses it;
* :func:`better_dipole_rd`: d'Eon 2012's "better dipole": the absorption-corrected diffusion constant
  D = (2 sigma_a + sigma_s') / (3 sigma_t'^2), the boundary from the exact Fresnel moments, and the
  exitance from the fluence and the flux together (Cphi phi + CE E);
* :func:`beam_diffusion_rd`: photon beam diffusion [Habel, Christensen & Jarosz 2013]: better
  dipoles along the refracted beam, weighted by where the beam first scatters, in closed form;
* :func:`burley_albedo_rd`: Christensen & Burley 2015's fit of the single-scattering albedo to the
  surface albedo, inverted (it has no eta, and it is 6-25 % above even the exact index-matched
  normal-incidence Rd for alpha' 0.5-0.99: not this configuration);
* :func:`transport_rd`: the plane-parallel transport equation solved numerically (the integral
  equation of the collision density, Nystrom with product integration): exact up to its grid,
  within 5e-5 of Chandrasekhar's H-function for eta = 1 and within 0.11 % of the walk at eta = 1.4;
* :func:`chandrasekhar_rd`: the exact Rd of an index-matched (eta = 1) isotropic medium under a
  collimated beam, 1 - H(mu0) sqrt(1 - albedo) [Chandrasekhar 1960], H by iterating its equation.

Measured against the Monte-Carlo walk (random_walk.py, 4 million photons per channel, stored in
optics/data; eta = 1.4), Rd per channel R, G, B and each model's relative error (``dermis profile``):

    skin1  Monte Carlo     0.40052(19)  0.18615(13)  0.09899(9)
           dipole          +2.3 %       +17.6 %      +29.9 %
           better dipole   -4.9 %       -9.5 %       -10.0 %
           beam diffusion  -0.1 %       +4.9 %       +14.1 %
           Burley albedo   +55 %        +107 %       +143 %
           transport       -0.05 %      +0.08 %      -0.09 %
    skin2  Monte Carlo     0.59760(18)  0.39721(18)  0.30307(12)
           dipole          -1.2 %       +2.6 %       +7.2 %
           better dipole   -1.9 %       -4.8 %       -6.8 %
           beam diffusion  -0.3 %       +0.0 %       +1.0 %
           Burley albedo   +31 %        +55 %        +74 %
           transport       +0.03 %      +0.07 %      +0.11 %

``transport`` is the model the real-time side's albedo comes from (SkinMedium.realtime_albedo).
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from ..errors import DermisError

ETA_SKIN = 1.4


def _alpha(alpha_prime) -> np.ndarray:
    a = np.asarray(alpha_prime, np.float64)
    if np.any(~np.isfinite(a)) or np.any((a < 0) | (a > 1)):
        raise DermisError("the reduced albedo sigma_s'/(sigma_s' + sigma_a) must lie in [0, 1]")
    return a


# --- the boundary ------------------------------------------------------------------------------------
def fresnel_diffuse_reflectance(eta) -> np.ndarray:
    """F_dr: the diffuse Fresnel reflectance of the boundary seen from inside [Egan & Hilgeman 1973 fit].

    F_dr = -1.440 / eta^2 + 0.710 / eta + 0.668 + 0.0636 eta, as used by Jensen et al. 2001.
    """
    eta = np.asarray(eta, np.float64)
    return -1.440 / eta**2 + 0.710 / eta + 0.668 + 0.0636 * eta


def boundary_coefficient(eta) -> np.ndarray:
    """A = (1 + F_dr) / (1 - F_dr) [Jensen et al. 2001]: how much the boundary reflects diffuse light back inside."""
    fdr = fresnel_diffuse_reflectance(eta)
    return (1.0 + fdr) / (1.0 - fdr)


@lru_cache(maxsize=64)
def _moments(eta: float) -> tuple[float, float]:
    # Gauss-Legendre on [0, 1], split at the critical angle's cosine (the kink of total internal reflection)
    x, w = np.polynomial.legendre.leggauss(200)
    mu_c = math.sqrt(max(0.0, 1.0 - 1.0 / (eta * eta))) if eta > 1.0 else 0.0
    c1 = c2 = 0.0
    for lo, hi in ((0.0, mu_c), (mu_c, 1.0)):
        if hi <= lo:
            continue
        mu = lo + (hi - lo) * 0.5 * (x + 1.0)
        f = fresnel_reflectance(mu, eta) * 0.5 * (hi - lo) * w
        c1 += float((f * mu).sum())
        c2 += float((f * mu * mu).sum())
    return c1, c2


def fresnel_moments(eta: float) -> tuple[float, float]:
    """(2 C1, 3 C2): the Fresnel moments of the boundary seen from inside [d'Eon & Irving 2011, Eq. 16].

    2 C1 = int_0^1 2 mu F(mu) dmu (the diffuse reflectance F_dr, exact), 3 C2 = int_0^1 3 mu^2 F(mu) dmu,
    F the unpolarised Fresnel reflectance at the inside cosine mu (1 past the critical angle).
    """
    c1, c2 = _moments(_check_eta(eta))
    return 2.0 * c1, 3.0 * c2


def fresnel_reflectance(cos_inside, eta: float) -> np.ndarray:
    """Unpolarised Fresnel reflectance for light inside a medium of relative index ``eta`` [Born & Wolf 1999, 1.5].

    ``cos_inside``: the cosine of the angle of incidence inside; 1 past the critical angle.
    """
    ci = np.clip(np.asarray(cos_inside, np.float64), 0.0, 1.0)
    if eta == 1.0:
        return np.zeros_like(ci)
    sin_t2 = eta * eta * (1.0 - ci * ci)
    ct = np.sqrt(np.clip(1.0 - sin_t2, 0.0, 1.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        rs = (eta * ci - ct) / (eta * ci + ct)
        rp = (eta * ct - ci) / (eta * ct + ci)
        r = 0.5 * (rs * rs + rp * rp)
    return np.where(sin_t2 >= 1.0, 1.0, np.nan_to_num(r, nan=1.0))


def _check_eta(eta) -> float:
    eta = float(eta)
    if not (math.isfinite(eta) and 1.0 <= eta <= 3.0):
        raise DermisError(f"eta = {eta!r} must lie in [1, 3]")
    return eta


# --- the models ----------------------------------------------------------------------------------------
def dipole_rd(alpha_prime, eta=ETA_SKIN) -> np.ndarray:
    """Total diffuse reflectance under the classical dipole [Jensen et al. 2001; Jensen & Buhler 2002, Eq. 5].

    Rd(alpha') = alpha'/2 (1 + exp(-4/3 A sqrt(3 (1 - alpha')))) exp(-sqrt(3 (1 - alpha'))): 0 for a
    black medium, 1 for a non-absorbing one, rising steeply as alpha' nears 1.
    """
    a = _alpha(alpha_prime)
    root = np.sqrt(3.0 * (1.0 - a))
    return 0.5 * a * (1.0 + np.exp(-4.0 / 3.0 * boundary_coefficient(eta) * root)) * np.exp(-root)


def dipole_rd_from_coefficients(sigma_s_prime, sigma_a, eta=ETA_SKIN) -> np.ndarray:
    """Rd from sigma_s' and sigma_a (any units, the same for both) [Jensen et al. 2001]."""
    s, a = np.asarray(sigma_s_prime, np.float64), np.asarray(sigma_a, np.float64)
    return dipole_rd(s / (s + a), eta)


def _dipole_geometry(sigma_s_prime_per_mm, sigma_a_per_mm, eta):
    s = np.asarray(sigma_s_prime_per_mm, np.float64)
    a = np.asarray(sigma_a_per_mm, np.float64)
    sigma_t = s + a
    z_r = 1.0 / sigma_t
    z_v = z_r * (1.0 + 4.0 / 3.0 * boundary_coefficient(eta))  # z_r + 4 A D, D = 1 / (3 sigma_t')
    return s / sigma_t, np.sqrt(3.0 * a * sigma_t), z_r, z_v


def dipole_profile_per_mm2(r_mm, sigma_s_prime_per_mm, sigma_a_per_mm, eta=ETA_SKIN) -> np.ndarray:
    """The classical dipole's R(r), 1/mm^2 [Jensen et al. 2001, Eq. 4's Rd(r)].

    R(r) = alpha'/(4 pi) [z_r (1 + s d_r) e^(-s d_r) / d_r^3 + z_v (1 + s d_v) e^(-s d_v) / d_v^3],
    s = sigma_tr = sqrt(3 sigma_a sigma_t'), z_r = 1/sigma_t', z_v = z_r (1 + 4A/3), d = sqrt(r^2 + z^2).
    ``r_mm`` broadcasts against the coefficients (r of shape (n, 1), RGB of shape (3,)).
    """
    alpha, s, z_r, z_v = _dipole_geometry(sigma_s_prime_per_mm, sigma_a_per_mm, eta)
    r = np.asarray(r_mm, np.float64)
    d_r, d_v = np.sqrt(r * r + z_r * z_r), np.sqrt(r * r + z_v * z_v)
    return alpha / (4.0 * math.pi) * (z_r * (1.0 + s * d_r) * np.exp(-s * d_r) / d_r**3
                                      + z_v * (1.0 + s * d_v) * np.exp(-s * d_v) / d_v**3)


def dipole_energy_within(r_mm, sigma_s_prime_per_mm, sigma_a_per_mm, eta=ETA_SKIN) -> np.ndarray:
    """The energy the classical dipole reflects inside radius r [Jensen et al. 2001, Eq. 4 integrated].

    Per source at depth z: int_0^r 2 pi r' (z (1 + s d) e^(-s d) / (4 pi d^3)) dr' = (e^(-s z) - z e^(-s D) / D) / 2,
    D = sqrt(r^2 + z^2); times alpha'. At r = inf it is :func:`dipole_rd`.
    """
    alpha, s, z_r, z_v = _dipole_geometry(sigma_s_prime_per_mm, sigma_a_per_mm, eta)
    r = np.asarray(r_mm, np.float64)
    big_r, big_v = np.sqrt(r * r + z_r * z_r), np.sqrt(r * r + z_v * z_v)
    return 0.5 * alpha * (np.exp(-s * z_r) - z_r * np.exp(-s * big_r) / big_r
                          + np.exp(-s * z_v) - z_v * np.exp(-s * big_v) / big_v)


def better_dipole_terms(alpha_prime, eta=ETA_SKIN):
    """The better dipole's quantities in units of the reduced mean free path 1/sigma_t' [d'Eon 2012].

    Returns (D, sigma_tr, z_r, z_v, C_phi, C_E): D = (2 - alpha')/3 (the absorption-corrected
    diffusion constant, times sigma_t'), sigma_tr = sqrt((1 - alpha')/D), the real source at z_r = 1,
    the negative image at z_v = -(1 + 4 A D) with A = (1 + 3 C2)/(1 - 2 C1), and the exitance
    weights C_phi = (1 - 2 C1)/4, C_E = (1 - 3 C2)/2.
    """
    a = _alpha(alpha_prime)
    two_c1, three_c2 = fresnel_moments(eta)
    big_a = (1.0 + three_c2) / (1.0 - two_c1)
    d = (2.0 - a) / 3.0
    sigma_tr = np.sqrt((1.0 - a) / d)
    z_r = np.ones_like(a)
    z_v = -(1.0 + 4.0 * big_a * d)
    return d, sigma_tr, z_r, z_v, 0.25 * (1.0 - two_c1), 0.5 * (1.0 - three_c2)


def better_dipole_rd(alpha_prime, eta=ETA_SKIN) -> np.ndarray:
    """Total diffuse reflectance of d'Eon 2012's better dipole, integrated over the surface in closed form.

    Rd = alpha' [C_phi (e^(-s z_r) - e^(-s |z_v|)) / (2 D s) + C_E (e^(-s z_r) + e^(-s |z_v|)) / 2],
    s = sigma_tr: the plane integrals of a point source's fluence, e^(-s z)/(2 D s), and flux, e^(-s z)/2.
    """
    a = _alpha(alpha_prime)
    d, s, z_r, z_v, c_phi, c_e = better_dipole_terms(a, eta)
    er, ev = np.exp(-s * z_r), np.exp(-s * np.abs(z_v))
    with np.errstate(divide="ignore", invalid="ignore"):
        fluence = np.where(s > 0, (er - ev) / (2.0 * d * np.where(s > 0, s, 1.0)), (np.abs(z_v) - z_r) / (2.0 * d))
    return a * (c_phi * fluence + c_e * 0.5 * (er + ev))


def beam_diffusion_rd(alpha_prime, eta=ETA_SKIN) -> np.ndarray:
    """Total diffuse reflectance of photon beam diffusion under a normal beam [Habel, Christensen & Jarosz 2013].

    Better dipoles [d'Eon 2012] at every depth t of the refracted beam, weighted by the density of
    first scattering alpha' e^(-t) (t in reduced mean free paths); each dipole's total is
    e^(-s t) [C_phi (1 - e^(-4 A D s)) / (2 D s) + C_E (1 + e^(-4 A D s)) / 2], so the beam integral is
    closed: Rd = alpha' / (1 + s) [...]. Single scattering is left to the diffusion (adding it on top
    overshoots the walk).
    """
    a = _alpha(alpha_prime)
    d, s, _, z_v, c_phi, c_e = better_dipole_terms(a, eta)
    gap = np.abs(z_v) - 1.0  # 4 A D
    with np.errstate(divide="ignore", invalid="ignore"):
        fluence = np.where(s > 0, -np.expm1(-gap * s) / (2.0 * d * np.where(s > 0, s, 1.0)), gap / (2.0 * d))
    return a / (1.0 + s) * (c_phi * fluence + c_e * 0.5 * (1.0 + np.exp(-gap * s)))


def burley_albedo_rd(alpha_prime, eta=ETA_SKIN) -> np.ndarray:
    """Rd from Christensen & Burley 2015's albedo inversion alpha = 1 - exp(-5.09406 A + 2.61188 A^2 - 4.31805 A^3).

    Their fit maps the surface albedo A (the total reflectance) to the single-scattering albedo of
    their Monte-Carlo media; solved here for A by Newton's method (the cubic is monotonic). It has
    no eta: ``eta`` is accepted for a common signature and ignored.
    """
    a = _alpha(alpha_prime)
    target = -np.log(np.clip(1.0 - a, 1e-300, 1.0))  # 5.09406 A - 2.61188 A^2 + 4.31805 A^3
    big_a = np.clip(target / 5.09406, 0.0, 1.0)
    for _ in range(60):
        f = 5.09406 * big_a - 2.61188 * big_a**2 + 4.31805 * big_a**3 - target
        big_a = np.clip(big_a - f / (5.09406 - 5.22376 * big_a + 12.95415 * big_a**2), 0.0, 1.0)
    return big_a


# --- the exact value without a boundary ---------------------------------------------------------------
def chandrasekhar_h(mu, albedo: float, nodes: int = 128) -> np.ndarray:
    """Chandrasekhar's H-function for isotropic scattering [Chandrasekhar 1960, Ch. V, Eq. 5.17].

    1/H(mu) = sqrt(1 - albedo) + albedo/2 int_0^1 mu' H(mu') / (mu + mu') dmu', iterated (damped) to
    convergence on Gauss-Legendre nodes, then evaluated at ``mu``. H(1) = 2.9078 for albedo 1.
    """
    albedo = float(albedo)
    if not (math.isfinite(albedo) and 0.0 <= albedo <= 1.0):
        raise DermisError(f"albedo = {albedo!r} must lie in [0, 1]")
    x, w = np.polynomial.legendre.leggauss(nodes)
    nu, w = 0.5 * (x + 1.0), 0.5 * w
    root = math.sqrt(1.0 - albedo)
    kernel = (w * nu)[None, :] / (nu[:, None] + nu[None, :])
    h = np.ones(nodes)
    for _ in range(100_000):
        new = 1.0 / (root + 0.5 * albedo * kernel @ h)
        if np.max(np.abs(new - h)) < 1e-14:
            h = new
            break
        h = 0.5 * (h + new)
    m = np.asarray(mu, np.float64)
    return 1.0 / (root + 0.5 * albedo * ((w * nu * h)[None, :] / (m.reshape(-1, 1) + nu[None, :])).sum(axis=1)).reshape(m.shape)


def chandrasekhar_rd(albedo: float, mu0: float = 1.0) -> float:
    """Total reflectance of a semi-infinite index-matched isotropic medium, beam at cosine mu0 [Chandrasekhar 1960].

    R(mu0) = 1 - H(mu0) sqrt(1 - albedo): exact, single and multiple scattering together.
    """
    return float(1.0 - chandrasekhar_h(mu0, albedo) * math.sqrt(1.0 - float(albedo)))


# --- the transport equation, solved ------------------------------------------------------------------
def _e1_moments(x):
    """The antiderivatives at x >= 0 of E1 and x E1: (-E2(x), -x E2(x) - E3(x)), for differences over elements."""
    from scipy.special import expn

    e2 = expn(2, x)
    return -e2, -x * e2 - expn(3, x)


def _depth_grid(alpha: float, fine: int, coarse: int) -> np.ndarray:
    """Optical depths: quadratic to 4 (the beam's first scatterings), geometric to where diffusion has died."""
    kappa = max(math.sqrt(3.0 * (1.0 - alpha)), 1e-3)  # the diffuse field's decay rate, about
    deepest = min(max(40.0, 36.0 / kappa), 2e4)
    return np.concatenate([4.0 * np.linspace(0.0, 1.0, fine + 1) ** 2, np.geomspace(4.0, deepest, coarse + 1)[1:]])


@lru_cache(maxsize=256)
def _transport(alpha: float, eta: float, fine: int, coarse: int, nodes: int) -> tuple[float, float]:
    t = _depth_grid(alpha, fine, coarse)
    n = len(t)
    lo, hi = t[:-1], t[1:]
    dt = hi - lo
    ti = t[:, None]
    kernel = np.zeros((n, n))

    def add_hats(i0, i1, c):
        """c * int K h_j for the hat functions h_j, from each element's int K and int K tau'."""
        kernel[:, :-1] += c * (hi * i0 - i1) / dt
        kernel[:, 1:] += c * (i1 - lo * i0) / dt

    # straight from one collision to the next: 1/2 E1(|t - t'|), integrated exactly on each element
    # (element k spans nodes k, k + 1; every bound is a node, so the antiderivatives are needed at nodes only)
    f0, f1 = _e1_moments(np.abs(ti - t[None, :]))
    right = lo[None, :] >= ti  # the element lies below node i: x = t' - t_i runs from t_k - t_i up
    sign = np.where(right, 1.0, -1.0)
    i0 = sign * (f0[:, 1:] - f0[:, :-1])  # int over the element of E1(|x|) dt'
    x1 = f1[:, 1:] - f1[:, :-1]  # int of |x| E1(|x|), oriented
    add_hats(i0, ti * i0 + x1, 0.5)
    # by total internal reflection (inside cosines below mu_c): 1/2 E1((t + t') / mu_c), exactly too
    mu_c = math.sqrt(1.0 - 1.0 / eta**2) if eta > 1.0 else 0.0
    if mu_c > 0.0:
        f0, f1 = _e1_moments((ti + t[None, :]) / mu_c)
        i0, x1 = f0[:, 1:] - f0[:, :-1], f1[:, 1:] - f1[:, :-1]
        add_hats(mu_c * i0, mu_c * (mu_c * x1 - ti * i0), 0.5)
    # by partial Fresnel reflection (cosines above mu_c, no singularity there): Gauss-Legendre in mu
    x, w = np.polynomial.legendre.leggauss(nodes)
    mus, ws = mu_c + (1.0 - mu_c) * 0.5 * (x + 1.0), 0.5 * (1.0 - mu_c) * w
    escape = np.zeros(n)  # int h_j(t') 1/2 int_0^1 (1 - F(mu)) e^(-t'/mu) dmu dt'
    for mu, wq, f in zip(mus, ws, fresnel_reflectance(mus, eta)):
        el, eh = np.exp(-lo / mu), np.exp(-hi / mu)
        j0 = mu * (el - eh)
        j1 = mu * (lo + mu) * el - mu * (hi + mu) * eh
        hats = np.zeros(n)
        hats[:-1] += (hi * j0 - j1) / dt
        hats[1:] += (j1 - lo * j0) / dt
        if f > 0.0:
            kernel += (0.5 * wq * f / mu) * np.outer(np.exp(-t / mu), hats)
        escape += 0.5 * wq * (1.0 - f) * hats
    psi = np.linalg.solve(np.eye(n) - alpha * kernel, np.exp(-t))  # collision density per entering photon
    reflected = float(alpha * escape @ psi)
    absorbed = float((1.0 - alpha) * np.sum(0.5 * (psi[:-1] + psi[1:]) * dt))
    return reflected, absorbed


def transport_rd(alpha_prime, eta=ETA_SKIN, *, fine: int = 160, coarse: int = 240, nodes: int = 48) -> np.ndarray:
    """Rd solved from the plane-parallel transport equation in integral form [Chandrasekhar 1960, Ch. I and XI].

    The collision density psi(t) of a normal beam entering an isotropic semi-infinite medium obeys
    psi(t) = e^(-t) + alpha' int_0^inf K(t, t') psi(t') dt', K = 1/2 E1(|t - t'|) (straight) +
    1/2 int_0^1 F(mu) e^(-(t + t')/mu) dmu/mu (once by the boundary, F its Fresnel reflectance from
    inside); Rd = alpha' int psi(t') 1/2 int_0^1 (1 - F(mu)) e^(-t'/mu) dmu dt'. Solved for
    piecewise-linear psi on a graded depth grid (collocation at the nodes, the singular kernels
    integrated exactly on each element): within 1e-5 of Chandrasekhar's H-function for eta = 1 up
    to alpha' = 0.99 (5e-5 there), grid error under 2e-4 relative, reflected + absorbed = 1 within 2e-3. Milliseconds per value, cached.
    """
    a = _alpha(alpha_prime)
    eta = _check_eta(eta)
    flat = [1.0 if v >= 1.0 else (0.0 if v <= 0.0 else _transport(float(v), eta, fine, coarse, nodes)[0])
            for v in a.reshape(-1)]
    return np.asarray(flat, np.float64).reshape(a.shape)


def transport_balance(alpha_prime: float, eta=ETA_SKIN) -> tuple[float, float]:
    """(reflected, absorbed) of :func:`transport_rd`'s solution: their sum is 1 up to the solver's error."""
    return _transport(float(alpha_prime), _check_eta(eta), 160, 240, 48)


RD_MODELS = {"dipole": dipole_rd, "better-dipole": better_dipole_rd, "beam-diffusion": beam_diffusion_rd,
             "burley-albedo": burley_albedo_rd, "transport": transport_rd}
RD_MODEL_DOCS = {
    "dipole": "classical dipole [Jensen et al. 2001]",
    "better-dipole": "better dipole [d'Eon 2012]",
    "beam-diffusion": "photon beam diffusion with better dipoles [Habel et al. 2013]",
    "burley-albedo": "Christensen & Burley 2015's albedo inversion (index-matched)",
    "transport": "plane-parallel transport equation, solved [Chandrasekhar 1960]",
}
