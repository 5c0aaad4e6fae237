"""Configurations implied by a bond graph (SPEC.md section 2), in canonical orientation.

Every unordered pair of bonds sharing an atom is one tee, every path of three bonds one
torsion, every unordered triple of neighbours of a centre one inversion; nothing is listed
twice.  The canonical orientation (shared with ``fix fam/topology`` and the data-file
writer) is:

* tee ``(a, c, b)``: vertex ``c`` in the middle, ``a < b``;
* torsion ``(a, b, c, d)``: path a-b-c-d with ``b < c``;
* inversion ``(c, a, b, d)``: centre ``c`` first, then its neighbours ``a < b < d``.

Atoms are identified by any sortable id (LAMMPS tags in practice).
"""

from __future__ import annotations

from collections import defaultdict
from itertools import combinations
from typing import Hashable, Iterable


def adjacency(bonds: Iterable[tuple[Hashable, Hashable]]) -> dict:
    """Neighbour sets of an undirected graph given as pairs (self-loops rejected)."""
    adj: dict = defaultdict(set)
    for i, j in bonds:
        if i == j:
            raise ValueError(f"self-bond on atom {i}")
        adj[i].add(j)
        adj[j].add(i)
    return adj


def canonical_bond(i, j) -> tuple:
    return (i, j) if i < j else (j, i)


def tees(adj: dict) -> list[tuple]:
    """All tees ``(a, c, b)`` with vertex c and a < b, sorted."""
    out = []
    for c, nb in adj.items():
        for a, b in combinations(sorted(nb), 2):
            out.append((a, c, b))
    return sorted(out)


def torsions(adj: dict) -> list[tuple]:
    """All paths of three bonds ``(a, b, c, d)`` with b < c (a != c, b != d, a != d), sorted."""
    out = []
    for b, nb in adj.items():
        for c in nb:
            if not b < c:
                continue
            for a in adj[b]:
                if a == c:
                    continue
                for d in adj[c]:
                    if d == b or d == a:
                        continue
                    out.append((a, b, c, d))
    return sorted(out)


def inversions(adj: dict) -> list[tuple]:
    """All ``(c, a, b, d)``: centre c and an ascending triple of its neighbours, sorted."""
    out = []
    for c, nb in adj.items():
        for a, b, d in combinations(sorted(nb), 3):
            out.append((c, a, b, d))
    return sorted(out)


def urey_bradley_pairs(adj: dict) -> list[tuple]:
    """Outer pairs (a, b) of every tee, one per tee (a pair shared by two tees appears twice)."""
    return [(a, b) for a, _, b in tees(adj)]


def configurations(bonds: Iterable[tuple]) -> dict[str, list[tuple]]:
    """Bonds, tees, torsions and inversions implied by ``bonds``, canonical and sorted."""
    bonds = sorted({canonical_bond(i, j) for i, j in bonds})
    adj = adjacency(bonds)
    return {"bonds": bonds, "angles": tees(adj), "dihedrals": torsions(adj),
            "impropers": inversions(adj)}


def canonical_angle(t: tuple) -> tuple:
    a, c, b = t
    return (a, c, b) if a < b else (b, c, a)


def canonical_dihedral(t: tuple) -> tuple:
    a, b, c, d = t
    return (a, b, c, d) if b < c else (d, c, b, a)


def canonical_improper(t: tuple) -> tuple:
    c, *rest = t
    return (c, *sorted(rest))
