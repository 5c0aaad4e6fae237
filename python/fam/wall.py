"""The rough wall: a fixed monolayer of spheres of diameter d_s = d_p/4 (SPEC.md section 4).

The wall spheres' centres lie in the plane ``z = z0`` (default 0), touching their lattice
neighbours (spacing d_s): hexagonal (close-packed rows, default) or square.  The wall covers
the footprint of a given, already rotated aggregate (its spheres' xy extent) plus a margin on
every side.  The aggregate sits above the wall (+z) and moves towards -z.

Layout (docs/architecture.md): wall atoms are type 2 (:data:`fam.datafile.WALL_TYPE`) in
molecule 2 (:data:`fam.datafile.WALL_MOL`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from fam.datafile import WALL_MOL, WALL_TYPE, DataFile

WALL_DIAMETER_RATIO = 0.25
LATTICES = ("hex", "square")


@dataclass
class Wall:
    """Wall sphere centres and their geometry.

    Attributes
    ----------
    x : (M, 3) array   centres (nm)
    d_s : float        wall sphere diameter (nm)
    z0 : float         plane of the centres (nm); the wall's top is at ``z0 + d_s/2``
    lattice : str      ``"hex"`` or ``"square"``
    """

    x: np.ndarray
    d_s: float
    z0: float
    lattice: str

    @property
    def top(self) -> float:
        """Height of the tops of the wall spheres (nm)."""
        return self.z0 + 0.5 * self.d_s


def lattice_points(xlo: float, xhi: float, ylo: float, yhi: float, spacing: float,
                   lattice: str = "hex", offset: tuple[float, float] = (0.0, 0.0)
                   ) -> np.ndarray:
    """2-D lattice points (M, 2) covering the rectangle, nearest-neighbour distance ``spacing``.

    ``hex``: rows ``spacing sqrt(3)/2`` apart, every other row shifted by ``spacing/2``.
    ``square``: a square grid.  The lattice is anchored at ``offset`` (nm), so the same
    rectangle always gives the same points.
    """
    if lattice not in LATTICES:
        raise ValueError(f"wall: unknown lattice '{lattice}' (expected one of {LATTICES})")
    dy = spacing * (math.sqrt(3.0) / 2.0 if lattice == "hex" else 1.0)
    ox, oy = offset
    j0, j1 = math.floor((ylo - oy) / dy), math.ceil((yhi - oy) / dy)
    pts = []
    for j in range(j0, j1 + 1):
        shift = 0.5 * spacing if (lattice == "hex" and j % 2) else 0.0
        i0 = math.floor((xlo - ox - shift) / spacing)
        i1 = math.ceil((xhi - ox - shift) / spacing)
        xs = ox + shift + spacing * np.arange(i0, i1 + 1)
        pts.append(np.column_stack([xs, np.full(len(xs), oy + j * dy)]))
    return np.vstack(pts)


def wall_for_aggregate(x_agg: np.ndarray, d_p: float, lattice: str = "hex",
                       margin: float | None = None, z0: float = 0.0,
                       offset: tuple[float, float] = (0.0, 0.0),
                       d_s: float | None = None) -> Wall:
    """Wall under an (already rotated) aggregate.

    Parameters
    ----------
    x_agg : (N, 3) array
        Aggregate sphere centres (nm), in the orientation of the impact.
    d_p : float
        Primary particle diameter (nm).
    lattice : {"hex", "square"}
    margin : float, optional
        Extra width (nm) on every side of the footprint (default ``2 d_p``).
    z0 : float
        Plane of the wall centres (nm).
    offset : (float, float)
        Lattice anchor in the plane (nm); randomise it to sample wall registry.
    d_s : float, optional
        Wall sphere diameter (default ``d_p/4``).
    """
    x_agg = np.asarray(x_agg, dtype=float)
    d_s = WALL_DIAMETER_RATIO * d_p if d_s is None else float(d_s)
    margin = 2.0 * d_p if margin is None else float(margin)
    a = 0.5 * d_p
    lo = x_agg[:, :2].min(axis=0) - a - margin
    hi = x_agg[:, :2].max(axis=0) + a + margin
    xy = lattice_points(lo[0], hi[0], lo[1], hi[1], d_s, lattice, offset)
    xyz = np.column_stack([xy, np.full(len(xy), float(z0))])
    return Wall(x=xyz, d_s=d_s, z0=float(z0), lattice=lattice)


def place_above_wall(x_agg: np.ndarray, d_p: float, wall_top: float,
                     gap: float | None = None) -> np.ndarray:
    """Translate the aggregate vertically so its lowest sphere is ``gap`` above ``wall_top``.

    Default gap ``d_p/2`` (SPEC.md section 4).  Only z changes.
    """
    x = np.array(x_agg, dtype=float)
    gap = 0.5 * d_p if gap is None else float(gap)
    x[:, 2] += wall_top + gap + 0.5 * d_p - x[:, 2].min()
    return x


def with_wall(data: DataFile, wall: Wall, mass_wall: float | None = None,
              z_headroom: float | None = None) -> DataFile:
    """A copy of an aggregate data file with the wall atoms appended (type 2, molecule 2).

    Wall atoms get ids after the aggregate's.  The box spans the wall (plus d_s) in x and
    y; in z from ``z0 - d_s`` to ``z_headroom`` (nm, default: the aggregate's height + 4 d_s)
    above the aggregate's highest centre.  Topology is unchanged (no wall bonds before the
    impact); wall velocities are zero when the aggregate has velocities.
    """
    n = data.n
    m = len(wall.x)
    x = np.vstack([data.x, wall.x])
    ids = np.concatenate([data.ids, np.arange(int(data.ids.max()) + 1,
                                              int(data.ids.max()) + 1 + m)])
    mol = np.concatenate([data.mol, np.full(m, WALL_MOL)])
    types = np.concatenate([data.types, np.full(m, WALL_TYPE)])
    masses = dict(data.masses)
    if mass_wall is not None:
        masses[WALL_TYPE] = mass_wall
    extent = float(np.ptp(data.x[:, 2])) if n else 0.0
    head = (extent + 4.0 * wall.d_s) if z_headroom is None else float(z_headroom)
    lo = np.minimum(x.min(axis=0), wall.x.min(axis=0)) - wall.d_s
    hi = x.max(axis=0) + wall.d_s
    hi[2] = x[:, 2].max() + head
    box = np.column_stack([lo, hi])
    vel = None
    if data.velocities is not None:
        vel = np.vstack([data.velocities, np.zeros((m, 3))])
    return DataFile(ids=ids, mol=mol, types=types, x=x, box=box, masses=masses,
                    velocities=vel, topo={k: list(v) for k, v in data.topo.items()},
                    counts=dict(data.counts), extra=dict(data.extra), comment=data.comment)
