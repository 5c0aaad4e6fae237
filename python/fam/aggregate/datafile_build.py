"""Turn an aggregate (sphere centres) into a FAM LAMMPS data file (:mod:`fam.datafile`).

Layout (docs/architecture.md): units nano, ``atom_style molecular``, aggregate atoms type 1 in
molecule 1, 2 atom types (type 2 = wall, mass of a d_p/4 sphere) so that a deck can add the
wall; bonds of type 1 for every touching pair (``|r - d_p| <= 1e-9 d_p``); optionally the
angles, dihedrals and impropers implied by the bond graph (:mod:`fam.topology`, canonical
orientation, type 1).

``extra ... per atom`` capacities (:data:`EXTRA_CAPACITY`)
----------------------------------------------------------
LAMMPS adds these to the largest per-atom count found in the file and allocates that many
slots for every atom it can hold (AtomVec grows in chunks of 16384 atoms), and the FAM
reference store (fix FAM/REFERENCE) keeps values parallel to the angle/dihedral/improper slots:
the capacities are the memory of an impact (docs/aggregates.md, "Data files").  They are the
largest per-atom counts measured during impacts (:data:`MEASURED_MAX`: cases 1, 9, 10, 11, 12,
0.1-200 m/s, three aggregates, stored with newton_bond on and off; with on a bond is stored on
one atom, an angle/dihedral/improper on its 2nd atom, with off on every atom of it) times
:data:`CAPACITY_MARGIN` = 2, rounded up; bonds keep the geometric bound 12 + 6 (kissing number
plus the two nearest shells of the d_p/4 wall, ``z_pp_max`` + ``z_ps_max`` of
inputs/fam_cases.json), so a bond overflow cannot happen.  An impact that exceeds a capacity
stops with fix fam/topology's error naming the read_data keyword (``increase
extra/dihedral/per/atom``, ...); raise the value with ``extra_capacity=`` then.
"""

from __future__ import annotations

import numpy as np

from fam.datafile import AGG_MOL, DataFile
from fam.geometry import coordination_number, radius_of_gyration, touching_pairs, zorder
from fam.params import NANO, load_cases, particle_mass
from fam.topology import configurations

#: density of aggregate and wall particles (kg/m^3), from inputs/fam_cases.json (SPEC.md section 3)
_MATERIAL = load_cases()["material"]
RHO_P = float(_MATERIAL["rho_p"])
RHO_S = float(_MATERIAL["rho_s"])
#: ratio d_s / d_p of wall sphere to primary particle diameter (SPEC.md section 4)
WALL_DIAMETER_RATIO = 0.25

#: largest per-atom counts measured during impacts (either newton_bond setting; 150 impacts,
#: docs/aggregates.md "Data files"): bonds 8 (coordination 8 incl. wall), angles 37,
#: dihedrals 131 and impropers 59 (newton_bond off; on: 28, 78, 30), special list 30
MEASURED_MAX = {
    "extra bond per atom": 8,
    "extra angle per atom": 37,
    "extra dihedral per atom": 131,
    "extra improper per atom": 59,
    "extra special per atom": 30,
}
#: capacity >= CAPACITY_MARGIN x MEASURED_MAX (tests/test_capacity.py)
CAPACITY_MARGIN = 2.0

#: aggregates of at least this many spheres are written in Z-order (:func:`fam.geometry.zorder`;
#: smaller ones keep the generator's order, as the bundled files do): at N = 10^5 the force
#: loops then run about 1.4x faster (docs/benchmarks.md, section 3)
ZORDER_MIN = 1000

EXTRA_CAPACITY = {
    "extra bond per atom": 18,       # geometric bound z_pp_max + z_ps_max = 12 + 6
    "extra angle per atom": 80,
    "extra dihedral per atom": 270,
    "extra improper per atom": 120,
    "extra special per atom": 60,
}


def sphere_mass_ag(d_nm: float, rho: float = RHO_P) -> float:
    """Mass of a sphere of diameter ``d_nm`` (nm) and density ``rho`` (kg/m^3), in attograms.

    20 nm at 2600 kg/m^3: 1.0891e-20 kg = 10.891 ag.
    """
    return particle_mass(d_nm * 1e-9, rho) * NANO["mass"]


def format_meta(meta: dict) -> str:
    """Deterministic ``key=value`` text for the data file's first line."""
    parts = []
    for k, v in meta.items():
        if isinstance(v, float):
            v = f"{v:.10g}"
        parts.append(f"{k}={v}")
    return " ".join(parts)


def parse_meta(comment: str) -> dict:
    """Inverse of :func:`format_meta` on a data file's first line (numbers become floats/ints)."""
    out: dict = {}
    for tok in comment.split():
        if "=" not in tok:
            continue
        k, v = tok.split("=", 1)
        for conv in (int, float):
            try:
                out[k] = conv(v)
                break
            except ValueError:
                continue
        else:
            out[k] = v
    return out


def particle_type_layout(diameters: np.ndarray, material: np.ndarray
                         ) -> tuple[list[tuple[float, int]], np.ndarray]:
    """Particle types of per-sphere diameters (nm) and materials (docs/architecture.md).

    Returns the types' ``(diameter, material)`` ascending by material, then diameter (type t
    at index t - 1) and each sphere's type (1-based).
    """
    keys = sorted({(int(m), float(d)) for d, m in zip(diameters, material)})
    index = {k: t for t, k in enumerate(keys, start=1)}
    types = np.array([index[(int(m), float(d))] for d, m in zip(diameters, material)])
    return [(d, m) for m, d in keys], types


def aggregate_datafile(x: np.ndarray, d_p: float, meta: dict | None = None,
                       topology: bool = True, margin: float | None = None,
                       extra_capacity: dict | None = None, diameters=None,
                       material=None, order: str = "auto") -> DataFile:
    """Build the :class:`~fam.datafile.DataFile` of an aggregate.

    Parameters
    ----------
    x : (N, 3) array
        Sphere centres (nm); shifted so that the centre of mass is at the origin.
    d_p : float
        Primary particle diameter (nm).
    meta : dict, optional
        Written (``key=value``) into the first line after ``R_g``, ``zeta_0`` which are
        computed here; put D_f, k_f, seed, method in it.
    topology : bool
        Also write the angles, dihedrals and impropers of the bond graph.
    margin : float, optional
        Gap (nm) between the aggregate's bounding sphere and the box faces (default d_p).
        The box is the cube around the bounding sphere, so it holds any rotation.
    extra_capacity : dict, optional
        Overrides of :data:`EXTRA_CAPACITY`.
    diameters, material : (N,) arrays, optional
        Per-sphere diameters (nm; ``d_p`` is then the population's geometric mean d_g, which
        sets the wall type's d_s) and material numbers (default 1): one atom type per
        distinct pair (:func:`particle_type_layout`), bonds of the pair's bond type
        (:func:`fam.pair_params.bond_type`) for spheres touching at (d_i + d_j)/2, and the
        ``Atom Type Labels`` of :mod:`fam.datafile`.  Without them: one type of d_p.
    order : str
        Atom order of the file: ``"given"`` (the order of ``x``), ``"zorder"`` (spatial,
        :func:`fam.geometry.zorder`; recorded as ``order=zorder`` in the first line) or
        ``"auto"`` (zorder from :data:`ZORDER_MIN` spheres on).
    """
    from fam.datafile import WALL_LABEL, type_label
    from fam.pair_params import bond_type, densities, n_bond_types

    if order not in ("auto", "given", "zorder"):
        raise ValueError(f"order must be auto, given or zorder, got {order!r}")
    x = np.asarray(x, dtype=float)
    n = len(x)
    dia = np.full(n, float(d_p)) if diameters is None else np.asarray(diameters, dtype=float)
    mat = np.ones(n, dtype=int) if material is None else np.asarray(material, dtype=int)
    spatial = order == "zorder" or (order == "auto" and n >= ZORDER_MIN)
    if spatial:
        perm = zorder(x)
        x, dia, mat = x[perm], dia[perm], mat[perm]
    kinds, ptype = particle_type_layout(dia, mat)
    K = len(kinds)
    rho = densities()
    if K == 1 and diameters is None:
        x = x - x.mean(axis=0)
        pairs = touching_pairs(x, d_p)
    else:  # centre of mass at the origin
        m = np.array([rho[int(mt)] for mt in mat]) * dia ** 3
        x = x - (m[:, None] * x).sum(axis=0) / m.sum()
        pairs = touching_pairs(x, dia)
    rg = radius_of_gyration(x)
    zeta0 = coordination_number(n, pairs)
    info = {"N": n, "d_p": float(d_p)}
    info.update(meta or {})
    info.update({"R_g": rg, "zeta_0": zeta0, "rg_convention": "centres"})
    if spatial:
        info["order"] = "zorder"
    ids = np.arange(1, n + 1)
    bonds = [(int(i) + 1, int(j) + 1) for i, j in pairs]
    topo: dict[str, list[tuple]] = {
        "bonds": [(bond_type(int(ptype[i - 1]), int(ptype[j - 1]), K), i, j)
                  for i, j in bonds]}
    if topology:
        conf = configurations(bonds)
        for key in ("angles", "dihedrals", "impropers"):
            topo[key] = [(1, *t) for t in conf[key]]
    half = float(np.max(np.linalg.norm(x, axis=1) + 0.5 * dia)) + (d_p if margin is None
                                                                     else margin)
    box = np.array([[-half, half]] * 3)
    extra = dict(EXTRA_CAPACITY)
    extra.update(extra_capacity or {})
    masses = {t: sphere_mass_ag(d, rho[m]) for t, (d, m) in enumerate(kinds, start=1)}
    masses[K + 1] = sphere_mass_ag(WALL_DIAMETER_RATIO * d_p, RHO_S)
    labels = {t: type_label(d, m) for t, (d, m) in enumerate(kinds, start=1)}
    labels[K + 1] = WALL_LABEL
    counts = {} if K == 1 else {"atom types": K + 1, "bond types": n_bond_types(K)}
    return DataFile(
        ids=ids, mol=np.full(n, AGG_MOL), types=ptype, x=x, box=box, masses=masses,
        topo=topo, extra=extra, comment=format_meta(info), counts=counts, type_labels=labels)
