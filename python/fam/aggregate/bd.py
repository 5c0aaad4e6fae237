"""The paper's aggregation: Brownian-dynamics particle-cluster aggregation in a control sphere.

Procedure (paper section 2.1, SPEC.md section 4)
------------------------------------------------
A seed sphere sits at the centre of a control sphere.  One at a time, a sphere is released
at a uniformly random point of the control-sphere surface (not overlapping the cluster) with
a Maxwellian velocity and moves by inertial Brownian dynamics in air (293.15 K,
mu = 1.821e-5 Pa s, mean free path 66 nm).  It attaches where it first touches the cluster
(exact contact, r = d_p, found on the straight segment of the step that reaches it); a
sphere that leaves the control sphere is discarded and a new one is released.

The paper does not say what the control sphere does once the cluster is as large as it, so
two readings are offered (docs/aggregates.md has the measured D_f of both):

* ``sphere="growing"`` (default): centred on the seed, radius ``max |x_j| + d_p + R_cs``, so
  ``R_cs`` is the gap between a released sphere and the cluster's circumscribing sphere.
  Small gaps let protruding tips capture most spheres (D_f ~ 2.2 at N = 40); large gaps
  approach diffusion-limited aggregation (D_f ~ 2.4): D_f grows with R_cs.
* ``sphere="fixed"``: a literal fixed radius ``R_cs`` about the seed; it must exceed the final
  cluster, and close to that size the confinement makes compact aggregates (D_f ~ 3).

Dynamics: per Cartesian component the Langevin equation
``dv = -v/tau dt + sqrt(2 kT/(m tau)) dW``, ``dx = v dt`` is advanced with its exact
Ornstein-Uhlenbeck solution over ``dt = tau/100`` (jointly Gaussian increments of x and v,
valid for any step), with the relaxation time of Eq. (1), ``tau = rho_p d_p^2 C_c / (18 mu)``,
and the Cunningham factor ``C_c = 1 + Kn [1.257 + 0.4 exp(-1.1/Kn)]``, ``Kn = 2 lambda/d_p``.

Speed-up that keeps the statistics: where the free distance ``r_free`` (gap to the nearest
cluster surface, and distance to the control-sphere surface) exceeds ``jump_factor`` times the
persistence length ``l = v_th tau``, the sphere jumps to a uniformly random point of a sphere
of radius ``r_free - l/2`` about it and its velocity is redrawn from the Maxwellian
(walk-on-spheres: the first-passage point of a free Brownian particle is uniform on any sphere
about its start, exactly in the diffusive limit, to O(l / r_free) for the inertial process).
Elsewhere the exact OU steps are taken in blocks, with vectorised contact detection.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.signal import lfilter

from fam.geometry import radius_of_gyration
from fam.aggregate.datafile_build import RHO_P  # kg/m^3, from inputs/fam_cases.json
from fam.params import particle_mass
from fam.rotation import as_generator

K_B = 1.380649e-23  # J/K
AIR_T = 293.15  # K
AIR_MU = 1.821e-5  # Pa s
AIR_MFP = 66e-9  # m


def cunningham(d_p_m: float, mfp_m: float = AIR_MFP) -> float:
    """Cunningham slip correction ``1 + Kn [1.257 + 0.4 exp(-1.1/Kn)]``, ``Kn = 2 lambda/d_p``."""
    kn = 2.0 * mfp_m / d_p_m
    return 1.0 + kn * (1.257 + 0.4 * math.exp(-1.1 / kn))


@dataclass(frozen=True)
class BrownianParticle:
    """Brownian properties of a primary particle in air (SI input, nm/ns output).

    Attributes
    ----------
    tau : float      relaxation time (ns), Eq. (1)
    v_th : float     thermal speed per component sqrt(kT/m) (nm/ns = m/s)
    persistence : float  v_th * tau (nm)
    diffusivity : float  kT tau / m (nm^2/ns)
    """

    tau: float
    v_th: float

    @property
    def persistence(self) -> float:
        return self.v_th * self.tau

    @property
    def diffusivity(self) -> float:
        return self.v_th ** 2 * self.tau

    @classmethod
    def in_air(cls, d_p_nm: float, rho: float = RHO_P, temperature: float = AIR_T,
               mu: float = AIR_MU, mfp: float = AIR_MFP) -> "BrownianParticle":
        d = d_p_nm * 1e-9
        tau = rho * d * d * cunningham(d, mfp) / (18.0 * mu)  # s
        mass = particle_mass(d, rho)
        v_th = math.sqrt(K_B * temperature / mass)  # m/s = nm/ns
        return cls(tau=tau * 1e9, v_th=v_th)


def ou_coefficients(tau: float, v_th: float, dt: float
                    ) -> tuple[float, float, float, float, float]:
    """Coefficients of the exact Ornstein-Uhlenbeck step over ``dt`` (any unit system).

    Returns ``(E, drift, sigma_v, c1, c2)`` such that, with independent standard normals
    ``xi1, xi2`` per component, ``v' = E v + sigma_v xi1`` and
    ``x' = x + drift v + c1 xi1 + c2 xi2`` reproduce the exact joint Gaussian law:
    ``E = exp(-dt/tau)``, ``drift = tau (1 - E)``, ``Var v' = v_th^2 (1 - E^2)``,
    ``Var x' = v_th^2 tau^2 (2h - 3 + 4E - E^2)`` (h = dt/tau),
    ``Cov(x', v') = v_th^2 tau (1 - E)^2``.
    """
    h = dt / tau
    e = math.exp(-h)
    em1 = -math.expm1(-h)  # 1 - e
    var_v = v_th ** 2 * (-math.expm1(-2 * h))
    var_x = v_th ** 2 * tau ** 2 * (2 * h - 3 + 4 * e - e * e)
    # series for small h avoids cancellation: 2h - 3 + 4e^-h - e^-2h = 2h^3/3 - h^4/2 + ...
    if h < 1e-2:
        var_x = v_th ** 2 * tau ** 2 * (2 * h ** 3 / 3 - h ** 4 / 2 + 7 * h ** 5 / 30)
    cov = v_th ** 2 * tau * em1 * em1
    sigma_v = math.sqrt(var_v)
    c1 = cov / sigma_v
    c2 = math.sqrt(max(var_x - c1 * c1, 0.0))
    return e, tau * em1, sigma_v, c1, c2


def ou_block(p: np.ndarray, v: np.ndarray, xi: np.ndarray, coefs: tuple
             ) -> tuple[np.ndarray, np.ndarray]:
    """Advance one particle ``K`` exact OU steps at once.

    Parameters
    ----------
    p, v : (3,) arrays   position (nm) and velocity (nm/ns) at the start
    xi : (2, K, 3) array standard normal numbers
    coefs : tuple        from :func:`ou_coefficients`

    Returns
    -------
    positions, velocities : (K, 3) arrays after steps 1..K
    """
    e, drift, sigma_v, c1, c2 = coefs
    vs, _ = lfilter([1.0], [1.0, -e], sigma_v * xi[0], axis=0, zi=(e * v)[None, :])
    v_before = np.vstack([v[None, :], vs[:-1]])
    path = np.cumsum(drift * v_before + c1 * xi[0] + c2 * xi[1], axis=0) + p
    return path, vs


def default_rcs(n: int, d_p: float, sphere: str = "growing") -> float:
    """Default control-sphere parameter (nm): gap ``d_p`` ("growing"), ``2 d_p sqrt(n)``
    ("fixed"); see the measured table in docs/aggregates.md."""
    return d_p if sphere == "growing" else 2.0 * d_p * math.sqrt(n)


@dataclass
class BDResult:
    """Output of :func:`bd_aggregate`: centres (nm, CM at origin), R_g (nm) and cost counters."""

    x: np.ndarray
    rg: float
    steps: int
    jumps: int
    released: int


def _first_contact(p0: np.ndarray, p1: np.ndarray, q: np.ndarray, d_p: float):
    """First contact of segments ``p0[k] -> p1[k]`` with spheres of radius d_p about ``q``.

    Returns ``(k, j, s)`` for the earliest segment k, centre j and fraction s, or None.
    """
    d = p1 - p0  # (K, 3)
    w = p0[:, None, :] - q[None, :, :]  # (K, n, 3)
    dd = np.einsum("ki,ki->k", d, d)[:, None]
    b = np.einsum("ki,kni->kn", d, w)
    c = np.einsum("kni,kni->kn", w, w) - d_p * d_p
    disc = b * b - dd * c
    with np.errstate(invalid="ignore", divide="ignore"):
        s = (-b - np.sqrt(np.where(disc >= 0, disc, 0.0))) / dd
    hit = (disc >= 0) & (b < 0) & (s <= 1.0) & (s >= -1e-12)
    rows = np.nonzero(hit.any(axis=1))[0]
    if len(rows) == 0:
        return None
    k = int(rows[0])
    sk = np.where(hit[k], s[k], np.inf)
    j = int(np.argmin(sk))
    return k, j, float(max(sk[j], 0.0))


def bd_aggregate(n: int, d_p: float, rcs: float, seed: int | np.random.Generator | None = 0,
                 steps_per_tau: int = 100, jump_factor: float = 4.0, block: int = 256,
                 particle: BrownianParticle | None = None, max_released: int = 10 ** 6,
                 sphere: str = "growing") -> BDResult:
    """Grow an ``n``-sphere aggregate by BD particle-cluster aggregation in a control sphere.

    Parameters
    ----------
    n : int
        Number of primary particles.
    d_p : float
        Primary particle diameter (nm).
    rcs : float
        Control-sphere radius (nm) about the seed.  ``sphere="growing"`` (default): the
        gap between the surface of a sphere released on the control sphere and the
        sphere circumscribing the cluster's spheres (radius ``max |x_j| + d_p + rcs``).
        ``sphere="fixed"``: the literal fixed radius (must exceed the final cluster, else
        RuntimeError).
    seed : int or numpy Generator
    steps_per_tau : int
        ``tau / dt`` (the paper: 100).
    jump_factor : float
        First-passage jumps where the free distance exceeds this many persistence lengths.
    block : int
        OU steps generated per vectorised block.
    particle : BrownianParticle, optional
        Default: :meth:`BrownianParticle.in_air` for ``d_p``.
    max_released : int
        Give up (RuntimeError) after this many released spheres.

    Returns
    -------
    BDResult
    """
    if sphere not in ("growing", "fixed"):
        raise ValueError(f"bd aggregation: sphere must be 'growing' or 'fixed', not '{sphere}'")
    if rcs <= (0.0 if sphere == "growing" else d_p):
        raise ValueError(f"bd aggregation: control-sphere radius {rcs} nm too small")
    rcs_param = float(rcs)
    rng = as_generator(seed)
    bp = particle or BrownianParticle.in_air(d_p)
    tau, v_th = bp.tau, bp.v_th
    ell = bp.persistence
    coefs = ou_coefficients(tau, v_th, tau / steps_per_tau)
    x = np.zeros((n, 3))
    m = 1
    steps = jumps = released = 0
    while m < n:
        q = x[:m]
        if sphere == "growing":
            rcs = float(np.max(np.linalg.norm(q, axis=1))) + d_p + rcs_param
        # release on the control sphere, not overlapping the cluster
        for _ in range(10000):
            u = rng.normal(size=3)
            p = rcs * u / np.linalg.norm(u)
            if np.min(np.linalg.norm(q - p, axis=1)) > d_p:
                break
        else:
            raise RuntimeError(f"bd aggregation: the cluster ({m} spheres) covers the control "
                               f"sphere R_cs={rcs} nm; use a larger R_cs")
        v = rng.normal(scale=v_th, size=3)
        released += 1
        if released > max_released:
            raise RuntimeError(f"bd aggregation: {max_released} spheres released without "
                               f"completing n={n} (R_cs={rcs} nm too large?)")
        kb = 16  # block length: short after release (most released spheres leave quickly)
        while True:
            gap = float(np.min(np.linalg.norm(q - p, axis=1))) - d_p
            free = min(gap, rcs - float(np.linalg.norm(p)))
            if free > jump_factor * ell:
                u = rng.normal(size=3)
                p = p + (free - 0.5 * ell) * u / np.linalg.norm(u)
                v = rng.normal(scale=v_th, size=3)
                jumps += 1
                kb = 16
                continue
            path, vs = ou_block(p, v, rng.normal(size=(2, kb, 3)), coefs)
            p0 = np.vstack([p[None, :], path[:-1]])
            contact = _first_contact(p0, path, q, d_p)
            out = np.nonzero(np.einsum("ki,ki->k", path, path) > rcs * rcs)[0]
            k_out = int(out[0]) if len(out) else kb
            if contact is not None and contact[0] <= k_out:
                k, j, s = contact
                steps += k + 1
                c = p0[k] + s * (path[k] - p0[k])
                c = q[j] + d_p * (c - q[j]) / np.linalg.norm(c - q[j])
                x[m] = c
                m += 1
                break
            if k_out < kb:
                steps += k_out + 1
                break  # left the control sphere: discard
            steps += kb
            p, v = path[-1], vs[-1]
            kb = min(2 * kb, block)
    x -= x.mean(axis=0)
    return BDResult(x=x, rg=radius_of_gyration(x), steps=steps, jumps=jumps, released=released)
