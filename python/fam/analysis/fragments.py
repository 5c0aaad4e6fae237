"""Fragments, radius of gyration and coordination of an aggregate after impact (SPEC.md s. 5).

The physics of the analysis lives here as small pure functions on arrays; the
MDAnalysis-style class (:mod:`fam.analysis.base`) and the readers (Universe, data file,
running LAMMPS instance) only collect the arrays and call :func:`analyze_state`.

Definitions (SPEC.md section 5)
-------------------------------
* Wall particles are atoms of the wall type **or** molecule 2 (:mod:`fam.datafile` layout:
  type 2, or the type labelled ``wall`` / the highest type of a polydisperse file, carried
  by :attr:`State.wall_type`); every other atom is an aggregate particle.
* Only aggregate-aggregate bonds (both atoms aggregate particles) count for coordination and
  fragments; aggregate-wall bonds only decide which fragments are bonded to the wall.  Bonds
  are classified by their atoms, not by their bond type, so a file with mistyped bonds still
  gives the right graph.  Bonds with type <= 0 (LAMMPS's mark of a broken bond) are ignored.
* A fragment is a connected component of the aggregate-aggregate bond graph; a free particle is
  a fragment of size 1 with R_g = 0.
* R_g of a fragment is over sphere centres, equal masses (all spheres are identical):
  R_g^2 = (1/n) sum |x_i - x_cm|^2.  With ``sphere_radius=a`` the FracVAL convention adds
  (3/5) a^2 per sphere (optional, off by default).
* zeta = 2 (number of aggregate-aggregate bonds) / (number of aggregate particles).
* Polydisperse / two-material aggregates (SPEC.md 7.1): with per-atom masses
  (:func:`mass_observables`) each fragment also gets its mass and its mass-weighted R_g,
  ``R_g,m^2 = sum m_i |x_i - x_m|^2 / sum m_i`` about its mass centre x_m (centres, no
  sphere term); they equal the number-based values for equal spheres.
* Regime of an impact, from the initial and final aggregate-aggregate bond sets:
  ``unchanged`` (identical bond sets; wall bonds do not count), ``restructured`` (one fragment
  holding every particle, bond set changed) or ``fragmented`` (at least one particle lost from
  the largest fragment, i.e. more than one fragment).
* Fragment motion: the centre-of-mass velocity of each fragment (nm/ns = m/s).  A fragment is
  ``deposited`` when any of its particles is bonded to the wall, ``rebound`` when it is not
  and its velocity along the wall normal is positive, otherwise ``free`` (not bonded, moving
  towards or along the wall).

Periodic images: coordinates are unwrapped along the bond graph with the minimum-image
convention (every bond is much shorter than half a box length), so fragments crossing a
periodic boundary get the right R_g whether or not the file carried image flags.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import breadth_first_order

from fam import geometry
from fam.datafile import WALL_MOL, WALL_TYPE
from fam.geometry import component_labels

REGIMES = ("unchanged", "restructured", "fragmented")


# --------------------------------------------------------------------------- small pieces

def wall_mask(types: np.ndarray, mol: np.ndarray | None = None, wall_type: int = WALL_TYPE,
              wall_mol: int = WALL_MOL) -> np.ndarray:
    """Boolean mask of wall particles: atom type ``wall_type`` or molecule ``wall_mol``.

    Parameters
    ----------
    types : (N,) int array
        LAMMPS atom types.
    mol : (N,) int array, optional
        Molecule IDs (omit for files without them).
    wall_type, wall_mol : int
        Type and molecule ID marking wall particles (2 and 2 in the FAM layout).
    """
    types = np.asarray(types)
    m = types == wall_type
    if mol is not None:
        m |= np.asarray(mol) == wall_mol
    return m


def split_bonds(bonds, ids: np.ndarray, is_wall: np.ndarray):
    """Split bonds into aggregate-aggregate and aggregate-wall lists of atom-id pairs.

    Parameters
    ----------
    bonds : (M, 2) or (M, 3) array-like
        Pairs ``(a, b)`` or rows ``(type, a, b)`` of atom IDs; rows with type <= 0 are dropped.
    ids : (N,) int array
        Atom IDs, row-parallel to ``is_wall``.
    is_wall : (N,) bool array

    Returns
    -------
    agg : set of (int, int)
        Aggregate-aggregate bonds as sorted id pairs (duplicates merged).
    wall : set of (int, int)
        Aggregate-wall bonds as (aggregate id, wall id).

    Raises
    ------
    ValueError
        If a bond names an atom that is not in ``ids``, or a wall-wall bond is present.
    """
    arr = np.asarray(bonds, dtype=np.int64)
    if arr.size == 0:
        return set(), set()
    if arr.ndim != 2 or arr.shape[1] not in (2, 3):
        raise ValueError(f"bonds must be (M, 2) pairs or (M, 3) (type, a, b) rows, got {arr.shape}")
    if arr.shape[1] == 3:
        arr = arr[arr[:, 0] > 0][:, 1:]
    ids = np.asarray(ids, dtype=np.int64)
    is_wall = np.asarray(is_wall, dtype=bool)
    # row of each bond atom by binary search over the sorted IDs (IDs are unique tags)
    if len(ids) == 0:
        raise ValueError(f"bond {int(arr[0, 0])}-{int(arr[0, 1])} names an atom that is not in "
                         "the system")
    order = np.argsort(ids, kind="stable")
    sid = ids[order]
    pos = np.minimum(np.searchsorted(sid, arr), len(sid) - 1)
    found = sid[pos] == arr
    rows = order[pos]
    wa, wb = is_wall[rows[:, 0]], is_wall[rows[:, 1]]
    bad = ~found.all(axis=1) | (arr[:, 0] == arr[:, 1]) | (wa & wb)
    if bad.any():                     # the first offending bond, as a scan in order finds it
        k = int(np.flatnonzero(bad)[0])
        a, b = int(arr[k, 0]), int(arr[k, 1])
        if not found[k].all():
            raise ValueError(f"bond {a}-{b} names an atom that is not in the system")
        if a == b:
            raise ValueError(f"self-bond on atom {a}")
        raise ValueError(f"wall-wall bond {a}-{b}: the wall is rigid and never bonds itself")
    a, b = arr[:, 0], arr[:, 1]
    onwall = wa | wb
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    agg = set(zip(lo[~onwall].tolist(), hi[~onwall].tolist()))
    wall = set(zip(np.where(wa, b, a)[onwall].tolist(), np.where(wa, a, b)[onwall].tolist()))
    return agg, wall


#: connected-component label of each aggregate particle, labels by decreasing fragment size
#: (ties: smallest member index); the graph helper of :mod:`fam.geometry`
fragment_labels = component_labels


def unwrap(x: np.ndarray, pairs: np.ndarray, box_lengths=None, periodic=(True, True, True)
           ) -> np.ndarray:
    """Coordinates made whole along the bond graph (minimum image on every bond).

    Parameters
    ----------
    x : (n, 3) float array
        Positions (nm).
    pairs : (M, 2) int array
        Bonds as row indices.
    box_lengths : (3,) float array, optional
        Box edge lengths (nm); without it ``x`` is returned unchanged.
    periodic : 3 bools
        Which dimensions are periodic.

    Returns
    -------
    (n, 3) float array
        Positions with each fragment contiguous (nm).
    """
    x = np.array(x, dtype=float)
    if box_lengths is None or len(pairs) == 0:
        return x
    L = np.asarray(box_lengths, dtype=float) * np.asarray(periodic, dtype=float)
    if not np.any(L > 0):
        return x
    n = len(x)
    pairs = np.asarray(pairs, dtype=np.int64).reshape(-1, 2)
    # no bond needs an image shift (every one shorter than half a periodic edge): the BFS
    # below would shift nothing either (by induction along it), so x is already whole
    Ls = np.where(L > 0, L, 1.0)
    if not np.any((np.round((x[pairs[:, 0]] - x[pairs[:, 1]]) / Ls) != 0) & (L > 0)):
        return x
    g = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n)).tocsr()
    g = g + g.T
    seen = np.zeros(n, dtype=bool)
    for root in range(n):
        if seen[root]:
            continue
        order, pred = breadth_first_order(g, root, directed=False, return_predecessors=True)
        seen[order] = True
        for k in order[1:]:                      # parents come before children in BFS order
            p = pred[k]
            d = x[k] - x[p]
            shift = np.where(L > 0, np.round(d / np.where(L > 0, L, 1.0)) * L, 0.0)
            x[k] = x[k] - shift
    return x


def radius_of_gyration(x: np.ndarray, sphere_radius: float | None = None) -> float:
    """Radius of gyration of equal spheres over their centres (nm).

    Parameters
    ----------
    x : (n, 3) float array
        Sphere centres (nm).
    sphere_radius : float, optional
        If given (nm), add (3/5) a^2 per sphere (FracVAL convention); default centres only.

    Returns
    -------
    float
        R_g in nm (0 for a single sphere with the centre convention).
    """
    x = np.asarray(x, dtype=float).reshape(-1, 3)
    if len(x) == 0:
        raise ValueError("radius of gyration of an empty set")
    if sphere_radius is None:
        return geometry.radius_of_gyration(x)
    return geometry.radius_of_gyration(x, sphere_radius, "fracval")


def coordination(n_particles: int, n_bonds: int) -> float:
    """Mean number of aggregate-aggregate bonds per particle, zeta = 2 n_bonds / n."""
    if n_particles <= 0:
        raise ValueError("coordination number of an empty aggregate")
    return 2.0 * n_bonds / n_particles


def classify_regime(initial_bonds: set, final_bonds: set, fragment_sizes, n_particles: int) -> str:
    """``unchanged`` | ``restructured`` | ``fragmented`` (SPEC.md section 5).

    Parameters
    ----------
    initial_bonds, final_bonds : set of (int, int)
        Aggregate-aggregate bonds (sorted id pairs) before and after the impact.
    fragment_sizes : sequence of int
        Fragment sizes after the impact.
    n_particles : int
        Number of aggregate particles.
    """
    if max(fragment_sizes) < n_particles:
        return "fragmented"
    if set(initial_bonds) == set(final_bonds):
        return "unchanged"
    return "restructured"


# --------------------------------------------------------------------------- state container

@dataclass
class State:
    """One configuration as plain arrays (the input of :func:`analyze_state`).

    Attributes
    ----------
    ids : (N,) int   atom IDs (LAMMPS tags)
    types : (N,) int atom types
    mol : (N,) int or None  molecule IDs
    x : (N, 3) float positions (nm)
    bonds : (M, 2) or (M, 3) int  bonds as id pairs or (type, a, b)
    v : (N, 3) float or None  velocities (nm/ns = m/s)
    box_lengths : (3,) float or None  periodic box edges (nm) for unwrapping
    periodic : 3 bools
    wall_type : int  atom type of the wall (2; the type labelled ``wall`` in a
        polydisperse file)
    masses : (N,) float or None  per-atom masses (attogram)
    diameters : (N,) float or None  per-atom diameters (nm; NaN for the wall)
    """

    ids: np.ndarray
    types: np.ndarray
    x: np.ndarray
    bonds: np.ndarray
    mol: np.ndarray | None = None
    v: np.ndarray | None = None
    box_lengths: np.ndarray | None = None
    periodic: tuple = (True, True, True)
    wall_type: int = WALL_TYPE
    masses: np.ndarray | None = None
    diameters: np.ndarray | None = None

    def aggregate(self, wall_type: int | None = None, wall_mol: int = WALL_MOL):
        """Aggregate part: (ids, x, v, agg bonds, wall bonds), ids ascending
        (``wall_type`` None: the state's :attr:`wall_type`)."""
        ids = np.asarray(self.ids, dtype=np.int64)
        wt = self.wall_type if wall_type is None else wall_type
        is_wall = wall_mask(self.types, self.mol, wt, wall_mol)
        agg_bonds, wall_bonds = split_bonds(self.bonds, ids, is_wall)
        keep = np.flatnonzero(~is_wall)
        keep = keep[np.argsort(ids[keep])]
        v = None if self.v is None else np.asarray(self.v, dtype=float)[keep]
        return ids[keep], np.asarray(self.x, dtype=float)[keep], v, agg_bonds, wall_bonds


def _pairs_as_rows(bonds: set, index: dict) -> np.ndarray:
    if not bonds:
        return np.zeros((0, 2), dtype=np.int64)
    return np.array([(index[a], index[b]) for a, b in sorted(bonds)], dtype=np.int64)


def fragment_table(ids, x, agg_bonds, wall_bonds=(), v=None, box_lengths=None,
                   periodic=(True, True, True), sphere_radius=None,
                   normal=(0.0, 0.0, 1.0)) -> list[dict]:
    """Per-fragment properties of an aggregate.

    Parameters
    ----------
    ids : (n,) int array
        Aggregate particle IDs.
    x : (n, 3) float array
        Positions (nm).
    agg_bonds : iterable of (int, int)
        Aggregate-aggregate bonds (atom IDs).
    wall_bonds : iterable of (int, int)
        Aggregate-wall bonds (aggregate id first).
    v : (n, 3) float array, optional
        Velocities (m/s); enables ``v_com`` and the rebound/free state.
    box_lengths, periodic
        Periodic box for unwrapping (see :func:`unwrap`).
    sphere_radius : float, optional
        FracVAL sphere term for R_g (nm); default centres only.
    normal : 3 floats
        Outward wall normal (the aggregate flies along -normal before the impact).

    Returns
    -------
    list of dict
        One dict per fragment, largest first: ``size``, ``ids`` (sorted), ``rg`` (nm),
        ``com`` (nm), ``n_bonds``, ``n_wall_bonds``, ``wall_bonded`` (bool), ``v_com`` (m/s,
        or None), ``v_normal`` (m/s, or None) and ``state`` (deposited|rebound|free|unknown).
    """
    ids = np.asarray(ids, dtype=np.int64)
    index = {int(t): k for k, t in enumerate(ids)}
    pairs = _pairs_as_rows(set(agg_bonds), index)
    lab = fragment_labels(len(ids), pairs)
    xu = unwrap(x, pairs, box_lengths, periodic)
    nfrag = int(lab.max()) + 1 if len(lab) else 0
    nb = np.bincount(lab[pairs[:, 0]], minlength=nfrag) if len(pairs) else np.zeros(nfrag, int)
    wall_count = np.zeros(nfrag, dtype=np.int64)
    for a, _w in wall_bonds:
        wall_count[lab[index[int(a)]]] += 1
    nrm = np.asarray(normal, dtype=float)
    nrm = nrm / np.linalg.norm(nrm)
    vv = None if v is None else np.asarray(v, dtype=float)
    # the rows of each fragment, ascending (a stable sort by label)
    members = np.split(np.argsort(lab, kind="stable"), np.cumsum(np.bincount(lab))[:-1]) \
        if nfrag else []
    rg_single = radius_of_gyration(np.zeros((1, 3)), sphere_radius)
    out = []
    for f in range(nfrag):
        rows = members[f]
        single = len(rows) == 1         # a singlet: its centre is its mean, R_g the sphere's
        rec = {
            "size": int(len(rows)),
            "ids": ids[rows].tolist(),
            "rg": rg_single if single else radius_of_gyration(xu[rows], sphere_radius),
            "com": (xu[rows[0]] if single else xu[rows].mean(axis=0)).tolist(),
            "n_bonds": int(nb[f]),
            "n_wall_bonds": int(wall_count[f]),
            "wall_bonded": bool(wall_count[f] > 0),
            "v_com": None,
            "v_normal": None,
        }
        if vv is not None:
            vc = vv[rows[0]] if single else vv[rows].mean(axis=0)
            rec["v_com"] = vc.tolist()
            rec["v_normal"] = float(vc @ nrm)
        if rec["wall_bonded"]:
            rec["state"] = "deposited"
        elif rec["v_normal"] is None:
            rec["state"] = "unknown"
        else:
            rec["state"] = "rebound" if rec["v_normal"] > 0 else "free"
        out.append(rec)
    return out


def _require_finite(ids, x, v, which: str) -> None:
    """ValueError naming the atoms whose positions or velocities are not finite (a run that
    blew up must not come back as a result)."""
    bad = ~np.all(np.isfinite(x), axis=1)
    if v is not None:
        bad |= ~np.all(np.isfinite(v), axis=1)
    if bad.any():
        shown = ", ".join(str(int(i)) for i in np.asarray(ids)[bad][:5])
        more = ", ..." if bad.sum() > 5 else ""
        raise ValueError(f"{which} state: non-finite positions or velocities of {int(bad.sum())} "
                         f"aggregate particle(s) (atom IDs {shown}{more}): the run became "
                         "unstable; no observables computed")


def analyze_state(final: State, initial: State | None = None, *, sphere_radius=None,
                  wall_type: int | None = None, wall_mol: int = WALL_MOL,
                  normal=(0.0, 0.0, 1.0), include_fragments: bool = True) -> dict:
    """Observables of one impact (SPEC.md sections 5 and 6).

    Parameters
    ----------
    final : State
        Configuration after the impact (aggregate, optionally with the wall).
    initial : State, optional
        Configuration before the impact; enables the ratios, regime and bond changes.  It
        must hold the same aggregate particle IDs as ``final``.
    sphere_radius : float, optional
        FracVAL sphere term for R_g (nm); default: centres only.
    wall_type, wall_mol : int
        Wall recognition (type or molecule ID); ``wall_type`` None: the state's.
    normal : 3 floats
        Outward wall normal for rebound detection.
    include_fragments : bool
        Include the per-fragment table under ``fragments``.

    Returns
    -------
    dict
        The observables of :data:`fam.observables.OBSERVABLES` (name, unit, meaning) whose
        source is ``analysis``, with ``initial`` also those of ``analysis+initial``; with
        ``include_fragments`` the per-fragment table under ``fragments``.
    """
    ids, x, v, agg_bonds, wall_bonds = final.aggregate(wall_type, wall_mol)
    n = len(ids)
    if n == 0:
        raise ValueError("no aggregate particles (every atom is a wall atom)")
    _require_finite(ids, x, v, "final")
    frags = fragment_table(ids, x, agg_bonds, wall_bonds, v, final.box_lengths, final.periodic,
                           sphere_radius, normal)
    sizes = [f["size"] for f in frags]
    dist: dict[int, int] = {}
    for s in sizes:
        dist[s] = dist.get(s, 0) + 1
    res = {
        "n_particles": n,
        "n_fragments": len(frags),
        "fragment_sizes": sizes,
        "size_distribution": {str(k): dist[k] for k in sorted(dist, reverse=True)},
        "largest_fragment": sizes[0],
        "rg_mean": float(np.mean([f["rg"] for f in frags])),
        "rg_largest": frags[0]["rg"],
        "n_bonds": len(agg_bonds),
        "zeta": coordination(n, len(agg_bonds)),
        "n_wall_bonds": len(wall_bonds),
        "n_wall_bonded": sum(f["wall_bonded"] for f in frags),
        "n_deposited": sum(f["state"] == "deposited" for f in frags),
        "n_rebound": sum(f["state"] == "rebound" for f in frags),
        "n_free": sum(f["state"] == "free" for f in frags),
        "deposited_particles": sum(f["size"] for f in frags if f["state"] == "deposited"),
        "rebound_particles": sum(f["size"] for f in frags if f["state"] == "rebound"),
    }
    if initial is not None:
        ids0, x0, _v0, agg0, _w0 = initial.aggregate(wall_type, wall_mol)
        _require_finite(ids0, x0, None, "initial")
        if not np.array_equal(ids0, ids):
            raise ValueError("initial and final states hold different aggregate particles "
                             f"({len(ids0)} vs {n} particles or different IDs)")
        frags0 = fragment_table(ids0, x0, agg0, (), None, initial.box_lengths,
                                initial.periodic, sphere_radius, normal)
        rg0 = float(np.mean([f["rg"] for f in frags0]))
        zeta0 = coordination(n, len(agg0))
        res.update({
            "rg0": rg0,
            "rg_ratio": res["rg_mean"] / rg0 if rg0 > 0 else None,
            "n_bonds0": len(agg0),
            "zeta0": zeta0,
            "zeta_ratio": res["zeta"] / zeta0 if zeta0 > 0 else None,
            "n_fragments0": len(frags0),
            "bonds_broken": len(agg0 - agg_bonds),
            "bonds_formed": len(agg_bonds - agg0),
            "regime": classify_regime(agg0, agg_bonds, sizes, n),
        })
    if include_fragments:
        res["fragments"] = frags
    return res


def mass_observables(final: State, initial: State | None = None, *,
                     wall_type: int | None = None, wall_mol: int = WALL_MOL) -> dict:
    """Per-particle diameters and mass-weighted fragment observables (SPEC.md 7.1).

    Needs ``final.masses`` (per atom, ag); ``diameters`` are reported when the state has
    them.  Returns ``diameters`` (nm, aggregate particles in atom-ID order, if known),
    ``mass_total`` (ag), ``fragment_masses`` (ag, fragments ordered as ``fragment_sizes``),
    ``largest_fragment_mass`` and ``largest_fragment_mass_fraction`` (of the fragment with
    the most particles), ``rg_mass_mean`` and ``rg_mass_largest`` (nm, mass-weighted R_g
    over centres); with ``initial`` also ``rg_mass0`` and ``rg_mass_ratio``.
    """
    if final.masses is None:
        raise ValueError("mass observables need per-atom masses")

    def per_fragment(state):
        ids, x, _v, agg, _w = state.aggregate(wall_type, wall_mol)
        order = {int(t): k for k, t in enumerate(np.asarray(state.ids, dtype=np.int64))}
        m = np.array([state.masses[order[int(t)]] for t in ids], dtype=float)
        frags = fragment_table(ids, x, agg, (), None, state.box_lengths, state.periodic)
        index = {int(t): k for k, t in enumerate(ids)}
        xu = unwrap(x, _pairs_as_rows(set(agg), index), state.box_lengths, state.periodic)
        out = []
        for f in frags:
            rows = np.array([index[t] for t in f["ids"]])
            mr = m[rows]
            cm = (mr[:, None] * xu[rows]).sum(axis=0) / mr.sum()
            rg = float(np.sqrt((mr * np.sum((xu[rows] - cm) ** 2, axis=1)).sum() / mr.sum()))
            out.append((float(mr.sum()), rg))
        return ids, order, out

    ids, order, frags = per_fragment(final)
    total = sum(mf for mf, _ in frags)
    res = {"mass_total": total, "fragment_masses": [mf for mf, _ in frags],
           "largest_fragment_mass": frags[0][0],
           "largest_fragment_mass_fraction": frags[0][0] / total,
           "rg_mass_mean": float(np.mean([rg for _, rg in frags])),
           "rg_mass_largest": frags[0][1]}
    if final.diameters is not None:
        res["diameters"] = [float(final.diameters[order[int(t)]]) for t in ids]
    if initial is not None and initial.masses is not None:
        _ids0, _o0, frags0 = per_fragment(initial)
        rg0 = float(np.mean([rg for _, rg in frags0]))
        res["rg_mass0"] = rg0
        res["rg_mass_ratio"] = res["rg_mass_mean"] / rg0 if rg0 > 0 else None
    return res
