"""Test-only builders of small FAM aggregates for the force regression tests.

A :class:`ForceCase` is one small aggregate: a capture geometry ``x0`` (where the reference
values are taken), a perturbed geometry ``x1`` (where energies and forces are compared), its
bond graph and the configurations :mod:`fam.topology` derives from it.  Builders cover the
shapes of SPEC.md section 2 that stress the styles: random trees, rings, high-coordination
centres (5-8 neighbours), nearly collinear chains (tee angles 1-12 deg from 180) and nearly
planar inversions; exact collinear and exact planar variants exercise the degenerate limits.

:func:`lammps_setup_commands` is the deck shared by the LAMMPS comparison tests (units nano,
``atom_style molecular``, FAM styles, no pair forces).  All lengths are nm.
"""

from __future__ import annotations

import ctypes
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from fam import topology as famtopo
from fam.datafile import DataFile, write_data

D_P = 20.0
"""Particle diameter of the test aggregates (nm): the bond length at capture."""
MASS = 10891.0
"""Mass of a 20 nm particle (attogram), irrelevant for ``run 0``."""

# Coefficients per interaction type (type 1 aggregate, type 2 "contains a type-2 atom").
# Realistic nano-unit values (SPEC.md Table 1, case 11/12 scale) ...
REALISTIC = {
    "bond": {1: (88934.6, D_P, 20.07589), 2: (144050.0, 0.95 * D_P, 0.96 * D_P)},
    "angle": {1: (1.0, 50.0), 2: (100.0, 1000.0)},
    "dihedral": {1: (2.0, ), 2: (20.0, )},
    "improper": {1: (2.0, ), 2: (0.02, )},
}
# ... and unit-ish values, for which every term contributes comparable forces.
UNITISH = {
    "bond": {1: (2.0, D_P, 1.1 * D_P), 2: (3.0, 0.97 * D_P, 1.05 * D_P)},
    "angle": {1: (300.0, 1.0), 2: (150.0, 2.5)},
    "dihedral": {1: (200.0, ), 2: (120.0, )},
    "improper": {1: (100.0, ), 2: (70.0, )},
}
COEFF_SETS = {"realistic": REALISTIC, "unitish": UNITISH}


@dataclass
class ForceCase:
    """One test aggregate.

    Attributes
    ----------
    name : str
        Builder name and seed, for test ids.
    x0, x1 : (N, 3) arrays
        Capture and comparison geometries (nm).
    bonds : list of (i, j)
        Bonds as 1-based atom tags.
    types : (N,) int array
        Atom types (1 or 2); an interaction is type 2 if it contains a type-2 atom.
    config : dict
        ``fam.topology.configurations`` of the bonds (tags, canonical orientation).
    """

    name: str
    x0: np.ndarray
    x1: np.ndarray
    bonds: list
    types: np.ndarray = None
    config: dict = field(default_factory=dict)

    def __post_init__(self):
        n = len(self.x0)
        if self.types is None:
            self.types = np.ones(n, dtype=int)
        self.config = famtopo.configurations(self.bonds)

    @property
    def n(self) -> int:
        return len(self.x0)

    def topology(self) -> dict:
        """Row-index topology with per-interaction types, for :mod:`fam.reference`."""
        out = {}
        for key, width in (("bonds", 2), ("angles", 3), ("dihedrals", 4), ("impropers", 4)):
            rows = np.array(self.config[key], dtype=int).reshape(-1, width) - 1
            out[key] = rows
            out[key[:-1] + "_types"] = self.interaction_types(rows)
        return out

    def interaction_types(self, rows: np.ndarray) -> np.ndarray:
        """1 for rows of type-1 atoms only, 2 if any atom is of type 2."""
        if len(rows) == 0:
            return np.zeros(0, dtype=int)
        return np.where((self.types[rows] == 2).any(axis=1), 2, 1)

    def box(self, margin: float = 3.0 * D_P) -> np.ndarray:
        """A box around both geometries with ``margin`` on every side (nm)."""
        both = np.vstack([self.x0, self.x1])
        return np.column_stack([both.min(axis=0) - margin, both.max(axis=0) + margin])

    def datafile(self, positions: np.ndarray | None = None, box=None) -> DataFile:
        """The case as a project data file (at ``x0`` unless ``positions`` is given)."""
        x = self.x0 if positions is None else positions
        topo = {}
        rows = self.topology()
        for key in ("bonds", "angles", "dihedrals", "impropers"):
            types = rows[key[:-1] + "_types"]
            topo[key] = [(int(t),) + tuple(int(a) for a in r)
                         for t, r in zip(types, self.config[key])]
        return DataFile(ids=np.arange(1, self.n + 1), mol=np.ones(self.n, dtype=int),
                        types=self.types.copy(), x=np.asarray(x, dtype=float),
                        box=self.box() if box is None else np.asarray(box, dtype=float),
                        masses={1: MASS, 2: MASS}, topo=topo, comment=self.name)

    def write(self, path: Path, positions: np.ndarray | None = None, box=None) -> Path:
        write_data(path, self.datafile(positions, box))
        return Path(path)


# --------------------------------------------------------------------------- geometry helpers
def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def _random_unit(rng: np.random.Generator) -> np.ndarray:
    return _unit(rng.normal(size=3))


def _perpendicular(v: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """A random unit vector perpendicular to ``v``."""
    w = rng.normal(size=3)
    w -= w @ _unit(v) * _unit(v)
    return _unit(w)


def _tilted(axis: np.ndarray, angle_deg: float, rng: np.random.Generator) -> np.ndarray:
    """Unit vector at ``angle_deg`` from ``axis`` with a random azimuth."""
    a = np.radians(angle_deg)
    return np.cos(a) * _unit(axis) + np.sin(a) * _perpendicular(axis, rng)


def _perturb(x: np.ndarray, rng: np.random.Generator, sigma: float) -> np.ndarray:
    return x + rng.normal(scale=sigma, size=x.shape)


def _mark_types(rng: np.random.Generator, n: int, frac: float = 0.25) -> np.ndarray:
    types = np.ones(n, dtype=int)
    types[rng.random(n) < frac] = 2
    return types


def _grow_tree(rng, x: list, bonds: list, parents: list, n_new: int, min_sep=0.8 * D_P):
    """Attach ``n_new`` atoms, each to a random atom of ``parents`` (0-based), away from others."""
    for _ in range(n_new):
        for _attempt in range(200):
            p = int(rng.choice(parents))
            cand = x[p] + D_P * (1.0 + rng.uniform(-0.02, 0.02)) * _random_unit(rng)
            if min(np.linalg.norm(cand - y) for y in x) > min_sep:
                break
        x.append(cand)
        bonds.append((p + 1, len(x)))
        parents.append(len(x) - 1)


# --------------------------------------------------------------------------- builders
def random_tree(rng: np.random.Generator, n: int = 10, sigma: float = 0.03 * D_P) -> ForceCase:
    """Random tree of ``n`` particles with bonds of length about d_p."""
    x, bonds = [np.zeros(3)], []
    _grow_tree(rng, x, bonds, [0], n - 1)
    x0 = np.array(x)
    return ForceCase("tree", x0, _perturb(x0, rng, sigma), bonds, _mark_types(rng, n))


def ring(rng: np.random.Generator, size: int = 5, branches: int = 3,
         sigma: float = 0.03 * D_P) -> ForceCase:
    """A puckered ring of ``size`` particles (one ring-closing bond) plus tree branches."""
    radius = D_P / (2.0 * np.sin(np.pi / size))
    phis = 2.0 * np.pi * np.arange(size) / size + rng.uniform(-0.1, 0.1, size)
    x = [np.array([radius * np.cos(p), radius * np.sin(p), rng.uniform(-0.15, 0.15) * D_P])
         for p in phis]
    bonds = [(k + 1, (k + 1) % size + 1) for k in range(size)]
    _grow_tree(rng, x, bonds, list(range(size)), branches)
    x0 = np.array(x)
    return ForceCase(f"ring{size}", x0, _perturb(x0, rng, sigma), bonds,
                     _mark_types(rng, len(x0)))


def compact_cluster(rng: np.random.Generator, n: int = 8, sigma: float = 0.03 * D_P) -> ForceCase:
    """Tree plus every extra contact within 1.15 d_p: many fused rings (triangles too)."""
    x, bonds = [np.zeros(3)], []
    _grow_tree(rng, x, bonds, [0], n - 1, min_sep=0.9 * D_P)
    x0 = np.array(x)
    have = {famtopo.canonical_bond(*b) for b in bonds}
    for i in range(n):
        for j in range(i + 1, n):
            if (i + 1, j + 1) not in have and np.linalg.norm(x0[i] - x0[j]) < 1.15 * D_P:
                bonds.append((i + 1, j + 1))
    return ForceCase("cluster", x0, _perturb(x0, rng, sigma), bonds, _mark_types(rng, n))


def hub(rng: np.random.Generator, k: int = 6, tails: int = 2,
        sigma: float = 0.03 * D_P) -> ForceCase:
    """A centre with ``k`` (5-8) bonded neighbours, some carrying a further particle."""
    dirs = []
    while len(dirs) < k:
        d = _random_unit(rng)
        if all(np.degrees(np.arccos(np.clip(d @ e, -1, 1))) > 35.0 for e in dirs):
            dirs.append(d)
    x = [np.zeros(3)] + [D_P * (1.0 + rng.uniform(-0.02, 0.02)) * d for d in dirs]
    bonds = [(1, j + 2) for j in range(k)]
    for j in rng.choice(k, size=tails, replace=False):
        x.append(x[j + 1] + D_P * _tilted(dirs[j], rng.uniform(20, 70), rng))
        bonds.append((j + 2, len(x)))
    x0 = np.array(x)
    return ForceCase(f"hub{k}", x0, _perturb(x0, rng, sigma), bonds, _mark_types(rng, len(x0)))


def collinear_chain(rng: np.random.Generator, n: int = 7, dev_deg=(1.0, 12.0),
                    sigma: float = 0.005 * D_P, fold: bool = False) -> ForceCase:
    """Chain whose tee angles are 180 deg minus a deviation drawn from ``dev_deg``.

    A deviation of (0, 0) makes the chain exactly straight; ``sigma`` (nm) is the
    perturbation of x1 (0 keeps x1 = x0 shifted rigidly, so exact limits stay exact).
    With ``fold`` the tee at the fourth atom is folded back instead: its angle is the
    deviation itself (near 0 deg).  A side branch at the second atom adds an inversion centre
    and more torsions.
    """
    direction = _random_unit(rng)
    x = [np.zeros(3)]
    for k in range(n - 1):
        x.append(x[-1] + D_P * direction)
        back = fold and k == 2
        direction = _tilted(-direction if back else direction, rng.uniform(*dev_deg), rng)
    x.append(x[1] + D_P * _perpendicular(x[2] - x[1], rng))  # branch: centre at atom 2
    bonds = [(k + 1, k + 2) for k in range(n - 1)] + [(2, n + 1)]
    x0 = np.array(x)
    x1 = _perturb(x0, rng, sigma) if sigma > 0 else x0 + rng.normal(size=3)
    name = "straight" if dev_deg[1] == 0 else ("folded" if fold else "collinear")
    return ForceCase(name, x0, x1, bonds, _mark_types(rng, len(x0)))


def planar_centre(rng: np.random.Generator, tilt_deg=(0.0, 6.0),
                  sigma: float = 0.005 * D_P) -> ForceCase:
    """Centre with three neighbours nearly in one plane (out-of-plane tilt from ``tilt_deg``).

    Each neighbour carries one more particle, so torsions through the centre exist.
    ``tilt_deg=(0, 0)`` with ``sigma=0`` is an exactly planar centre.
    """
    normal = _random_unit(rng)
    e1 = _perpendicular(normal, rng)
    e2 = np.cross(normal, e1)
    x = [np.zeros(3)]
    for p in np.radians([0.0, 120.0, 240.0]) + rng.uniform(-0.3, 0.3, 3):
        t = np.radians(rng.uniform(*tilt_deg)) * rng.choice([-1.0, 1.0])
        x.append(D_P * (np.cos(t) * (np.cos(p) * e1 + np.sin(p) * e2) + np.sin(t) * normal))
    bonds = [(1, 2), (1, 3), (1, 4)]
    for j in (1, 2, 3):
        x.append(x[j] + D_P * _tilted(x[j], rng.uniform(30.0, 80.0), rng))
        bonds.append((j + 1, len(x)))
    x0 = np.array(x)
    x1 = _perturb(x0, rng, sigma) if sigma > 0 else x0 + rng.normal(size=3)
    name = "planar" if tilt_deg[1] == 0 else "nearplanar"
    return ForceCase(name, x0, x1, bonds, _mark_types(rng, len(x0)))


def random_cases(seed: int = 20261213, count: int = 60) -> list[ForceCase]:
    """``count`` random cases cycling through every builder (fixed seed: reproducible)."""
    rng = np.random.default_rng(seed)
    makers = [
        lambda: random_tree(rng, int(rng.integers(5, 13))),
        lambda: ring(rng, int(rng.integers(3, 8)), int(rng.integers(0, 4))),
        lambda: compact_cluster(rng, int(rng.integers(5, 9))),
        lambda: hub(rng, int(rng.integers(5, 9)), int(rng.integers(0, 3))),
        lambda: collinear_chain(rng, int(rng.integers(5, 9))),
        lambda: planar_centre(rng),
    ]
    cases = []
    for k in range(count):
        case = makers[k % len(makers)]()
        case.name = f"{case.name}-{k}"
        cases.append(case)
    return cases


def degenerate_cases(seed: int = 7) -> list[ForceCase]:
    """Exactly straight chains and exactly planar centres (x1 = x0 rigidly shifted)."""
    rng = np.random.default_rng(seed)
    return [collinear_chain(rng, 6, dev_deg=(0.0, 0.0), sigma=0.0),
            planar_centre(rng, tilt_deg=(0.0, 0.0), sigma=0.0)]


# --------------------------------------------------------------------------- LAMMPS deck
def lammps_setup_commands(datafile: Path | str, coeffs: dict, newton: str = "on",
                          processors: str | None = None, ghost_cutoff: float = 4.0 * D_P,
                          boundary: str = "f f f") -> list[str]:
    """Commands that read ``datafile`` and define all four FAM styles with ``coeffs``.

    Parameters
    ----------
    datafile : path
        Data file written by :meth:`ForceCase.write`.
    coeffs : dict
        Per style a mapping type -> coefficient tuple (like :data:`UNITISH`).
    newton : str
        ``newton_bond`` setting ("on" or "off"), applied with ``newton on <newton>``.
    processors : str, optional
        Arguments of the ``processors`` command (e.g. "3 1 1").
    ghost_cutoff : float
        ``comm_modify cutoff`` (nm): must exceed the extent of any 4-atom interaction.
    """
    cmds = ["units nano", "atom_style molecular", "atom_modify sort 0 0.0",
            f"boundary {boundary}", f"newton on {newton}"]
    if processors:
        cmds.append(f"processors {processors}")
    cmds += [f"read_data {datafile}",
             "pair_style zero 1.0", "pair_coeff * *",
             # nsq: binning a 100+ nm box with a 1 nm pair cutoff costs 0.5 s per run 0
             "neighbor 0.5 nsq",
             "special_bonds lj 0 1 1",
             f"comm_modify cutoff {ghost_cutoff}",
             "bond_style fam", "angle_style fam", "dihedral_style fam", "improper_style fam"]
    cmds += coeff_commands(coeffs)
    cmds += ["thermo_style custom step pe ebond eangle edihed eimp", "thermo_modify norm no"]
    return cmds


def coeff_commands(coeffs: dict, only: str | None = None) -> list[str]:
    """``*_coeff`` commands for every style; with ``only``, other styles get zero stiffness."""
    out = []
    for style in ("bond", "angle", "dihedral", "improper"):
        for t, vals in sorted(coeffs[style].items()):
            vals = list(vals)
            if only is not None and style != only and only != "all":
                if style == "bond":
                    vals[0] = 0.0
                elif style == "angle":
                    vals = [0.0, 0.0]
                else:
                    vals = [0.0]
            out.append(f"{style}_coeff {t} " + " ".join(f"{v:.17g}" for v in vals))
    return out


def only_coeffs(coeffs: dict, style: str) -> dict:
    """Reference coefficients matching :func:`coeff_commands` with ``only=style``."""
    if style == "all":
        return coeffs
    return {style: coeffs[style]}


def thermo_energies(lmp) -> dict:
    """Per-style and total energies of the last run (zJ)."""
    return {"bond": lmp.get_thermo("ebond"), "angle": lmp.get_thermo("eangle"),
            "dihedral": lmp.get_thermo("edihed"), "improper": lmp.get_thermo("eimp"),
            "total": lmp.get_thermo("pe")}


def gather(lmp, name: str = "f") -> np.ndarray:
    """Per-atom 3-vector ``name`` of all atoms, ordered by atom ID (collective call)."""
    n = int(lmp.get_natoms())
    return np.ctypeslib.as_array(lmp.gather_atoms(name, 1, 3), shape=(3 * n,)).reshape(n, 3).copy()


def scatter_positions(lmp, x: np.ndarray) -> None:
    """Set the positions of all atoms (ordered by atom ID) (collective call)."""
    flat = np.ascontiguousarray(x, dtype=float).ravel()
    lmp.scatter_atoms("x", 1, 3, (ctypes.c_double * len(flat))(*flat))


def force_floor(coeffs: dict, only: str) -> float:
    """Absolute force scale (pN) below which force comparisons are absolute.

    The force of a 1e-3 nm stretch of the stiffest spring, or of a 1e-4 rad bend of the
    stiffest angular term (k / d_p per radian): round-off of forces that vanish (rigidly moved
    equilibrium geometries) is eps * k * |x|, far below 1e-9 of this floor.
    """
    styles = ("bond", "angle", "dihedral", "improper") if only == "all" else (only,)
    scale = 0.0
    for style in styles:
        for vals in coeffs[style].values():
            if style == "bond":
                scale = max(scale, vals[0] * 1e-3)
            elif style == "angle":
                scale = max(scale, vals[1] * 1e-3, vals[0] / D_P * 1e-4)
            else:
                scale = max(scale, vals[0] / D_P * 1e-4)
    return scale


def relative_error(a: np.ndarray, b: np.ndarray, floor: float) -> float:
    """|a - b| / max(|b|, floor) with Frobenius norms."""
    return float(np.linalg.norm(np.asarray(a) - np.asarray(b))
                 / max(np.linalg.norm(np.asarray(b)), floor))
