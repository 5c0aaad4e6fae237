"""Small geometric helpers shared by the aggregate, wall and analysis code.

All lengths are in the caller's unit (nm in the project); positions are ``(N, 3)`` arrays of
sphere centres.

Radius of gyration convention (SPEC.md section 4)
-------------------------------------------------
Everywhere in FAM the radius of gyration is taken over sphere *centres*,
``R_g^2 = (1/N) sum |x_i - x_cm|^2`` (a monomer has ``R_g = 0``).  FracVAL-style generators
add each sphere's own ``(3/5) a^2`` (a = sphere radius); :func:`radius_of_gyration` offers that
as ``convention="fracval"``.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components as _cc
from scipy.spatial import cKDTree

#: relative tolerance that defines "touching": |r - d_p| <= CONTACT_RTOL * d_p
CONTACT_RTOL = 1e-9


def center_of_mass(x: np.ndarray) -> np.ndarray:
    """Centre of mass of identical spheres (the mean of the centres), same unit as ``x``."""
    return np.asarray(x, dtype=float).mean(axis=0)


def radius_of_gyration(x: np.ndarray, a: float | None = None,
                       convention: str = "centres") -> float:
    """Radius of gyration of identical spheres.

    Parameters
    ----------
    x : (N, 3) array
        Sphere centres (nm).
    a : float, optional
        Sphere radius (nm); required for ``convention="fracval"``.
    convention : {"centres", "fracval"}
        ``"centres"`` (project default): over the centres only.  ``"fracval"``: adds each
        sphere's own ``(3/5) a^2`` to ``R_g^2``.

    Returns
    -------
    float
        R_g in the unit of ``x``.
    """
    x = np.asarray(x, dtype=float)
    rg2 = float(np.mean(np.sum((x - x.mean(axis=0)) ** 2, axis=1)))
    if convention == "centres":
        return float(np.sqrt(rg2))
    if convention == "fracval":
        if a is None:
            raise ValueError("radius_of_gyration: convention 'fracval' needs the sphere radius a")
        return float(np.sqrt(rg2 + 0.6 * a ** 2))
    raise ValueError(f"radius_of_gyration: unknown convention '{convention}' "
                     "(expected 'centres' or 'fracval')")


def prescribed_rg(n: np.ndarray | int, a: float, d_f: float, k_f: float) -> np.ndarray | float:
    """Fractal law ``R_g = a (n / k_f)^(1/D_f)`` (Filippov et al. 2000), unit of ``a``."""
    return a * (np.asarray(n, dtype=float) / k_f) ** (1.0 / d_f)


def pair_distances(x: np.ndarray, cutoff: float) -> tuple[np.ndarray, np.ndarray]:
    """All pairs closer than ``cutoff``: returns ``(pairs (M, 2) with i < j, distances (M,))``."""
    x = np.asarray(x, dtype=float)
    pairs = cKDTree(x).query_pairs(cutoff, output_type="ndarray")
    if len(pairs) == 0:
        return np.zeros((0, 2), dtype=int), np.zeros(0)
    pairs = pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]
    d = np.linalg.norm(x[pairs[:, 0]] - x[pairs[:, 1]], axis=1)
    return pairs, d


def _contact_distances(d_p, pairs: np.ndarray) -> np.ndarray | float:
    """Contact distance of each pair: d_p, or (d_i + d_j)/2 for per-sphere diameters."""
    if np.ndim(d_p) == 0:
        return float(d_p)
    d = np.asarray(d_p, dtype=float)
    return 0.5 * (d[pairs[:, 0]] + d[pairs[:, 1]])


def touching_pairs(x: np.ndarray, d_p, rtol: float = CONTACT_RTOL) -> np.ndarray:
    """Index pairs ``(i, j)``, i < j, sorted, with ``|r_ij - r0_ij| <= rtol r0_ij`` (bonds).

    ``d_p`` is one diameter (``r0 = d_p``) or one per sphere (``r0_ij = (d_i + d_j)/2``,
    polydisperse aggregates, SPEC.md 7.1).
    """
    pairs, d = pair_distances(x, float(np.max(d_p)) * (1.0 + 2 * rtol))
    r0 = _contact_distances(d_p, pairs)
    return pairs[np.abs(d - r0) <= rtol * r0]


def overlapping_pairs(x: np.ndarray, d_p, rtol: float = CONTACT_RTOL) -> np.ndarray:
    """Index pairs closer than ``r0_ij (1 - rtol)`` (overlaps; none in a valid aggregate);
    ``d_p`` as :func:`touching_pairs`."""
    pairs, d = pair_distances(x, float(np.max(d_p)))
    r0 = _contact_distances(d_p, pairs)
    return pairs[d < r0 * (1.0 - rtol)]


def mass_radius_of_gyration(x: np.ndarray, diameters, rho=1.0, own: bool = False) -> float:
    """Mass-weighted radius of gyration of spheres of diameters ``diameters`` (unit of x).

    ``R_g^2 = sum m_i |x_i - x_cm|^2 / sum m_i`` with ``m_i ~ rho_i d_i^3`` and the mass
    centre ``x_cm``; ``own=True`` adds each sphere's ``(3/5) a_i^2`` (FracVAL's polydisperse
    definition, Moran et al. 2019).  Equals :func:`radius_of_gyration` for equal spheres.
    """
    x = np.asarray(x, dtype=float)
    d = np.broadcast_to(np.asarray(diameters, dtype=float), (len(x),))
    m = np.broadcast_to(np.asarray(rho, dtype=float), (len(x),)) * d ** 3
    cm = (m[:, None] * x).sum(axis=0) / m.sum()
    rg2 = float((m * np.sum((x - cm) ** 2, axis=1)).sum() / m.sum())
    if own:
        rg2 += float((m * 0.6 * (0.5 * d) ** 2).sum() / m.sum())
    return float(np.sqrt(rg2))


#: graphs up to this many nodes are labelled by union-find in Python (faster than scipy's
#: sparse set-up there); the labels do not depend on the method
SMALL_GRAPH = 256


def component_labels(n: int, pairs: np.ndarray) -> np.ndarray:
    """Connected-component label of each of ``n`` nodes given index pairs (graph edges).

    Parameters
    ----------
    n : int
        Number of nodes (0..n-1).
    pairs : (M, 2) int array
        Edges as node indices.

    Returns
    -------
    (n,) int array
        Labels 0..n_components-1, numbered by decreasing component size, ties broken by the
        smallest member index (deterministic).
    """
    pairs = np.asarray(pairs, dtype=np.int64).reshape(-1, 2)
    if n <= SMALL_GRAPH:        # union-find: scipy's sparse set-up costs more at this size
        parent = list(range(n))

        def root(i):
            while parent[i] != i:
                parent[i] = parent[parent[i]]
                i = parent[i]
            return i

        for a, b in pairs.tolist():
            ra, rb = root(a), root(b)
            if ra != rb:
                parent[max(ra, rb)] = min(ra, rb)
        roots = np.array([root(i) for i in range(n)], dtype=np.int64)
        _u, lab = np.unique(roots, return_inverse=True)
        ncomp = len(_u)
    else:
        g = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
        ncomp, lab = _cc(g, directed=False)
    sizes = np.bincount(lab, minlength=ncomp)
    first = np.full(ncomp, n)
    np.minimum.at(first, lab, np.arange(n))
    order = np.lexsort((first, -sizes))         # size descending, then first member
    relabel = np.empty(ncomp, dtype=np.int64)
    relabel[order] = np.arange(ncomp)
    return relabel[lab]


def connected_components(n: int, pairs: np.ndarray) -> list[list[int]]:
    """Connected components (lists of indices ascending, largest first, ties by the smallest
    member) of a graph on ``n`` nodes; the lists of :func:`component_labels`."""
    if n == 0:
        return []
    lab = component_labels(n, pairs)
    order = np.argsort(lab, kind="stable")
    ends = np.cumsum(np.bincount(lab))[:-1]
    return [[int(i) for i in c] for c in np.split(order, ends)]


def coordination_number(n: int, pairs: np.ndarray) -> float:
    """Mean number of bonds per particle, ``zeta = 2 M / n`` for ``M`` bonds."""
    return 2.0 * len(pairs) / n if n else 0.0


def check_aggregate(x: np.ndarray, d_p, rtol: float = CONTACT_RTOL) -> np.ndarray:
    """Validate an aggregate: no overlaps, connected through touching pairs.

    ``d_p``: one diameter or one per sphere (as :func:`touching_pairs`).  Returns the
    touching pairs; raises ValueError naming the first problem found.
    """
    over = overlapping_pairs(x, d_p, rtol)
    if len(over):
        i, j = over[0]
        r = np.linalg.norm(np.asarray(x)[i] - np.asarray(x)[j])
        r0 = float(np.ravel(_contact_distances(d_p, over[:1]))[0])
        raise ValueError(f"aggregate: spheres {i} and {j} overlap (r = {r:.12g}, "
                         f"contact distance {r0:.12g})")
    pairs = touching_pairs(x, d_p, rtol)
    comps = connected_components(len(x), pairs)
    if len(comps) > 1:
        raise ValueError(f"aggregate: not connected ({len(comps)} components, sizes "
                         f"{[len(c) for c in comps]})")
    return pairs


def zorder(x: np.ndarray, bits: int = 21) -> np.ndarray:
    """Permutation that puts points in Z-order (Morton order) of a ``2**bits`` grid over their
    bounding box: points close in space become close in the order (ties keep their order).

    LAMMPS stores atoms in the order of the data file and streams its topology lists in that
    order, so a spatially ordered file keeps bonded atoms close in memory (docs/aggregates.md,
    "Atom order").
    """
    x = np.asarray(x, dtype=float)
    if len(x) == 0:
        return np.zeros(0, dtype=int)
    lo = x.min(axis=0)
    span = np.maximum(x.max(axis=0) - lo, 1e-300)
    top = (1 << bits) - 1
    q = np.minimum((x - lo) / span * top, top).astype(np.uint64)
    code = np.zeros(len(x), dtype=np.uint64)
    for b in range(bits):
        for axis in range(3):
            code |= ((q[:, axis] >> np.uint64(b)) & np.uint64(1)) << np.uint64(3 * b + axis)
    return np.argsort(code, kind="stable")
