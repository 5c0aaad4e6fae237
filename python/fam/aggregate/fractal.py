"""Fractal-dimension estimators for an existing aggregate (to check what a generator made).

Three estimators, all over sphere centres:

* :func:`df_rg_growth` -- the R_g-N fit over sub-clusters: the first n spheres in file order
  (growth order for particle-cluster aggregates: these *are* the cluster's past states),
  ``ln(R_g/a) = ln(k_f^(-1/D_f)) + ln(n)/D_f`` fitted for ``n_min <= n <= N``; gives D_f
  and k_f.  Pool several aggregates with :func:`df_rg_growth_population`.
* :func:`df_pair_correlation` -- mass-radius scaling of the pair correlation: the mean number
  of centres within r of a centre, ``C(r) ~ r^D_f``, fitted for ``2 d_p <= r <= R_g`` (the
  range below the finite-size cutoff); order-independent.
* :func:`df_box_counting` -- number of cubic boxes of edge eps that contain a centre,
  ``N(eps) ~ eps^-D_f`` for ``d_p <= eps <= 2 R_g``, averaged over grid offsets.

The last two are biased for N ~ 40 (few decades of scaling); use them for ordering and
rough checks, the R_g-N fit for the number.
"""

from __future__ import annotations

import numpy as np

from fam.geometry import radius_of_gyration


def rg_prefixes(x: np.ndarray) -> np.ndarray:
    """R_g (over centres) of the first n spheres, for n = 1..N (nm)."""
    x = np.asarray(x, dtype=float)
    n = np.arange(1, len(x) + 1)[:, None]
    s1 = np.cumsum(x, axis=0)
    s2 = np.cumsum(np.sum(x * x, axis=1))
    rg2 = s2 / n[:, 0] - np.sum((s1 / n) ** 2, axis=1)
    return np.sqrt(np.maximum(rg2, 0.0))


def _fit_rg_n(ns: np.ndarray, rgs: np.ndarray, a: float) -> tuple[float, float]:
    slope, icpt = np.polyfit(np.log(ns), np.log(rgs / a), 1)
    d_f = 1.0 / slope
    return float(d_f), float(np.exp(-icpt * d_f))


def df_rg_growth(x: np.ndarray, d_p: float, n_min: int = 6) -> tuple[float, float]:
    """(D_f, k_f) from the R_g-N fit over growth-order sub-clusters, ``n_min <= n <= N``."""
    return df_rg_growth_population([x], d_p, n_min)


def df_rg_growth_population(xs: list[np.ndarray], d_p: float, n_min: int = 6
                            ) -> tuple[float, float]:
    """(D_f, k_f) from the R_g-N points of several aggregates pooled in one fit."""
    ns, rgs = [], []
    for x in xs:
        rg = rg_prefixes(x)
        k = np.arange(1, len(rg) + 1)
        sel = k >= n_min
        ns.append(k[sel])
        rgs.append(rg[sel])
    if not ns or sum(len(v) for v in ns) < 2:
        raise ValueError(f"fractal: need aggregates with more than n_min={n_min} spheres")
    return _fit_rg_n(np.concatenate(ns), np.concatenate(rgs), 0.5 * d_p)


def df_pair_correlation(x: np.ndarray, d_p: float, n_r: int = 12) -> float:
    """D_f from the mass-radius scaling of the pair correlation, ``2 d_p <= r <= R_g``."""
    x = np.asarray(x, dtype=float)
    rg = radius_of_gyration(x)
    r_hi = max(rg, 2.5 * d_p)
    r = np.geomspace(2.0 * d_p, r_hi, n_r)
    d = np.linalg.norm(x[:, None, :] - x[None, :, :], axis=2)
    counts = np.array([(np.sum(d <= ri) - len(x)) / len(x) + 1.0 for ri in r])
    slope, _ = np.polyfit(np.log(r), np.log(counts), 1)
    return float(slope)


def df_box_counting(x: np.ndarray, d_p: float, n_eps: int = 8, offsets: int = 8,
                    seed: int = 0) -> float:
    """D_f from box counting of the centres, ``d_p <= eps <= 2 R_g``, offset-averaged."""
    x = np.asarray(x, dtype=float)
    rg = radius_of_gyration(x)
    eps = np.geomspace(d_p, max(2.0 * rg, 2.0 * d_p), n_eps)
    rng = np.random.default_rng(seed)
    shifts = rng.random((offsets, 3))
    counts = []
    for e in eps:
        c = [len(np.unique(np.floor(x / e + s), axis=0)) for s in shifts]
        counts.append(np.mean(c))
    slope, _ = np.polyfit(np.log(eps), np.log(counts), 1)
    return float(-slope)


def fractal_report(path) -> dict:
    """Estimates for the aggregate atoms (type 1; every particle type of a polydisperse file)
    of a data file (d_p from the bond length; d_g of a polydisperse file, whose report adds
    the FracVAL-convention R_g the growth prescribed, ``R_g_fracval``)."""
    from fam.datafile import AGG_TYPE, particle_diameters, particle_types, read_data

    from .datafile_build import parse_meta
    from .polydisperse import cluster_rg

    data = read_data(path)
    kinds = particle_types(data)
    sel = np.isin(data.types, list(kinds)) if kinds else data.types == AGG_TYPE
    x = data.x[sel]
    meta = parse_meta(data.comment)
    d_p = meta.get("d_p")
    if d_p is None:
        idx = data.index()
        lengths = [np.linalg.norm(data.x[idx[i]] - data.x[idx[j]]) for t, i, j in data.bonds()
                   if t == 1]
        if not lengths:
            raise ValueError(f"fractal: {path} has no d_p in its first line and no bonds")
        d_p = float(np.median(lengths))
    out = {"file": str(path), "N": int(len(x)), "d_p": float(d_p),
           "R_g": radius_of_gyration(x), "rg_convention": "centres"}
    if len(x) > 6:
        if meta.get("order") == "zorder":    # the file order is not the growth order
            out["D_f_rg_n"] = out["k_f_rg_n"] = None
            out["rg_n_skipped"] = ("the file is in Z-order, not in growth order: the R_g-n fit "
                                   "needs the growth order (docs/aggregates.md, 'Atom order')")
        else:
            out["D_f_rg_n"], out["k_f_rg_n"] = df_rg_growth(x, d_p)
        out["D_f_pair_correlation"] = df_pair_correlation(x, d_p)
        out["D_f_box_counting"] = df_box_counting(x, d_p)
    if kinds and len(kinds) > 1:
        out["R_g_fracval"] = cluster_rg(x, 0.5 * particle_diameters(data)[sel])
    for k in ("D_f", "k_f", "method", "seed", "sigma_g", "growth_rg_convention"):
        if k in meta:
            out[f"recorded_{k}"] = meta[k]
    return out
