"""fix fam/topology in parallel: the same topology events and the same final
state with 1, 2 and 3 MPI ranks and newton_bond on and off.

Two random aggregates collide head-on at 2 x 20 m/s: bonds form on contact and the impact
fragments them.  The contacts come from LAMMPS's pair lists or (``neighcheck``, no pair
style) from the fix's own cell search: both must give the same events.  ``listcheck yes``
compares every patched topology list with LAMMPS's own build, entry by entry.  Every run prints the cumulative broken/formed counters at every step (the
event sequence) and writes its final state; all runs must agree exactly on the event
sequence and the final bond/angle/dihedral/improper sets, and to round-off on positions.
"""

from __future__ import annotations

import numpy as np
import pytest

import topology_util as tu
from conftest import run_lmp
from fam.datafile import read_data

NSTEPS = 700


def two_aggregates(tmp_path):
    xa, ba = tu.random_aggregate(9, seed=31)
    xb, bb = tu.random_aggregate(9, seed=32)
    # A on the left, B on the right, 1 nm gap along x
    xa = xa - xa.mean(axis=0)
    xb = xb - xb.mean(axis=0)
    shift = xa[:, 0].max() - xb[:, 0].min() + tu.D_P + 1.0
    xb[:, 0] += shift
    x = np.vstack([xa, xb])
    n = len(xa)
    bonds = ba + [(a + n, b + n) for a, b in bb]
    v = np.zeros_like(x)
    v[:n, 0] = 20.0
    v[n:, 0] = -20.0
    # keep nearby pairs clear of the thresholds (no knife-edge events at step 1)
    assert tu.margin_ok(x, np.ones(len(x), int), bonds, rel=1e-3)
    f = tmp_path / "collide.data"
    tu.make_data(f, x, bonds, np.ones(len(x), int), velocities=v, with_configs=True, pad=5.0)
    return f


def deck_file(tmp_path, datafile, newton, tag, search="pairlist"):
    """search: "pairlist" (contacts from LAMMPS's pair lists) or "own" (neighcheck: the
    fix's own cell search, no pair style)."""
    out = tmp_path / f"final_{tag}.data"
    events = tmp_path / f"events_{tag}.txt"
    text = tu.deck(datafile, newton_bond=newton, boundary="s s s", dt=5e-4,
                   damping="13.37 0.1337 30.0",
                   topo_args="listcheck yes" + (" neighcheck agg" if search == "own" else ""))
    if search == "own":
        text = tu.without_pair_style(text)
    text += "\n".join([
        "variable nb equal f_topo[1]",
        "variable nf equal f_topo[2]",
        "variable n3 equal f_topo[3]",
        "variable n4 equal f_topo[4]",
        f'fix ev all print 1 "$(step) ${{nb}} ${{nf}} ${{n3}} ${{n4}}" file {events} screen no',
        "thermo 500",
        f"run {NSTEPS}",
        f"write_data {out} nocoeff",
    ]) + "\n"
    deck = tmp_path / f"in.{tag}"
    deck.write_text(text)
    return deck, out, events


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("mpi")
    data = two_aggregates(tmp)
    results = {}
    for newton in ("on", "off"):
        for nprocs in (1, 2, 3):
            for search in ("pairlist", "own"):
                tag = f"{newton}{nprocs}" + ("own" if search == "own" else "")
                deck, out, events = deck_file(tmp, data, newton, tag, search)
                proc = run_lmp(deck, nprocs=nprocs, cwd=tmp, timeout=300)
                ev = np.loadtxt(events, comments="#")
                results[tag] = (read_data(out), ev, proc.stdout)
    return results


def test_collision_fragments_and_forms_bonds(runs):
    data, ev, _ = runs["on1"]
    assert ev[-1, 1] > 0, "no bond broke"
    assert ev[-1, 2] > 0, "no bond formed"
    from fam import topology as famtopo
    adj = famtopo.adjacency([(a, b) for _, a, b in data.topo["bonds"]])
    # connected components of the final bond graph (isolated atoms count as fragments)
    seen, ncomp = set(), 0
    for t in map(int, data.ids):
        if t in seen:
            continue
        ncomp += 1
        stack = [t]
        while stack:
            u = stack.pop()
            if u in seen:
                continue
            seen.add(u)
            stack.extend(adj.get(u, ()))
    assert ncomp >= 3, f"only {ncomp} fragments"
    final_bonds = [(a, b) for _, a, b in tu.typed_sets(data)["bonds"]]
    assert tu.typed_sets(data) == tu.expected_topology(final_bonds, data.types)


@pytest.mark.parametrize("tag", ["on2", "on3", "off1", "off2", "off3",
                                 "on1own", "on2own", "on3own", "off1own", "off2own", "off3own"])
def test_same_events_and_final_state(runs, tag):
    ref_data, ref_ev, _ = runs["on1"]
    data, ev, _ = runs[tag]
    np.testing.assert_array_equal(ev, ref_ev)
    assert tu.typed_sets(data) == tu.typed_sets(ref_data)
    # and the parallel regeneration is exactly the enumeration of the final bond graph
    final_bonds = [(a, b) for _, a, b in tu.typed_sets(data)["bonds"]]
    assert tu.typed_sets(data) == tu.expected_topology(final_bonds, data.types)
    order = np.argsort(data.ids)
    ref_order = np.argsort(ref_data.ids)
    np.testing.assert_allclose(data.x[order], ref_data.x[ref_order], atol=1e-6, rtol=0)


# ---------------------------------------------------------------- a wall that never moves
def wall_and_singlets(tmp_path):
    """A grid of wall spheres (type 2, at rest) and singlets gliding down onto it along +x:
    they touch the wall one after another, on both sides of the box's middle."""
    wall = [(x, y, 0.0) for x in np.arange(-97.5, 98.0, 15.0) for y in (-30.0, 0.0, 30.0)]
    rng = np.random.default_rng(7)
    singlets = [(x0, y, tu.R0_WALL + 0.5 + 2.5 * k / 7)
                for k, (x0, y) in enumerate((x0, y) for x0 in (-70.0, -35.0, -5.0, 25.0)
                                            for y in (-30.0, 0.0))]
    x = np.array(singlets + wall, float)
    x[:len(singlets), :2] += rng.uniform(-2.0, 2.0, (len(singlets), 2))
    v = np.zeros_like(x)
    v[:len(singlets), 0] = 30.0
    v[:len(singlets), 2] = -4.0
    types = [1] * len(singlets) + [2] * len(wall)
    f = tmp_path / "wall.data"
    tu.make_data(f, x, [], types, velocities=v, with_configs=False)
    return f


@pytest.mark.parametrize("nprocs", [1, 2])
def test_static_cells_follow_reordered_atoms(tmp_path, nprocs):
    """The own search keeps the cells of the atoms that never move (the wall) between
    neighbor builds; LAMMPS's spatial sorting (every 10 steps) and migrations between ranks
    give those atoms other indices as the singlets move.  The own search must find the same
    wall contacts, on the same steps, as the pair-list search."""
    data = wall_and_singlets(tmp_path)
    events = {}
    for search in ("pairlist", "own"):
        ev = tmp_path / f"ev_{search}.txt"
        text = tu.deck(data, boundary="s s s", dt=5e-4, damping="13.37 0.1337 30.0",
                       topo_args="neighcheck agg" if search == "own" else "")
        text = text.replace("atom_modify sort 0 0.0", "atom_modify sort 10 8.0")
        if search == "own":
            text = tu.without_pair_style(text)
        text += "\n".join([
            "variable nf equal f_topo[2]",
            f'fix ev all print 1 "$(step) ${{nf}}" file {ev} screen no',
            "run 1500",
        ]) + "\n"
        deck = tmp_path / f"in.{search}"
        deck.write_text(text)
        run_lmp(deck, nprocs=nprocs, cwd=tmp_path, timeout=300)
        events[search] = np.loadtxt(ev, comments="#")
    assert events["pairlist"][-1, 1] >= 4, "too few wall contacts to test"
    np.testing.assert_array_equal(events["own"], events["pairlist"])
