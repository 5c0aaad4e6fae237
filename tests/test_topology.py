"""fix fam/topology: breaking, creation, regeneration, special lists, output.

Every LAMMPS result is compared with an independent prediction: the bond set from the
positions (:func:`topology_util.contact_bonds`) and the configurations
:mod:`fam.topology` derives from it, read back from LAMMPS through ``write_data``.
Positions are moved between steps with a tiny time step (1e-9 ns) so that the events of a
step are decided by the positions the test placed.
"""

from __future__ import annotations

import numpy as np
import pytest

import topology_util as tu
from fam import reference as famref
from fam import topology as famtopo

TINY_DT = 1e-9


def set_positions(lmp, x):
    """Move every atom (serial instance) to x[tag-1]."""
    ids = lmp.numpy.extract_atom("id")
    xl = lmp.numpy.extract_atom("x")
    nlocal = lmp.extract_global("nlocal")
    for k in range(nlocal):
        xl[k, :] = x[ids[k] - 1]


def zero_velocities(lmp):
    v = lmp.numpy.extract_atom("v")
    v[: lmp.extract_global("nlocal"), :] = 0.0


def fvec(lmp, fix="topo"):
    return [lmp.extract_fix(fix, 0, 1, k) for k in range(8)]


# these tests move atoms by hand into contact (up to 10 % inside r0, sometimes next to a
# third atom): the guards against contacts deep inside r0 are off (tests/test_guards.py)
NOCHECK = "contactcheck no"


def start(new_lammps, tmp_path, x, bonds, types, newton="on", topo_args="", search="pairlist",
          **kw):
    """search "own": neighcheck agg and no pair style (fam/topology's own contact search)."""
    f = tmp_path / "in.data"
    tu.make_data(f, x, bonds, types, with_configs=kw.pop("with_configs", False),
                 reverse=kw.pop("reverse", False), extra=kw.pop("extra", None))
    lmp = new_lammps()
    if search == "own":
        topo_args = f"neighcheck agg {topo_args}"
    topo_args = f"{topo_args} {NOCHECK}"
    text = tu.deck(f, newton_bond=newton, topo_args=topo_args, dt=kw.pop("dt", TINY_DT), **kw)
    lmp.commands_string(tu.without_pair_style(text) if search == "own" else text)
    return lmp


def with_wall(x_agg, bonds, seed):
    """Aggregate resting above a wall patch (no wall contacts yet); types 1 and 2."""
    zmin = x_agg[:, 2].min()
    c = x_agg[:, :2].mean(axis=0)
    wall = tu.wall_patch(c, zmin - 0.5 * tu.D_P - 3.0, 45.0)
    x = np.vstack([x_agg, wall])
    types = np.array([1] * len(x_agg) + [2] * len(wall))
    return x, bonds, types


# --------------------------------------------------------------------------- setup


@pytest.mark.parametrize("newton", ["on", "off"])
@pytest.mark.parametrize("variant", ["none", "canonical", "reversed"])
def test_setup_normalises_to_the_bond_graph(new_lammps, tmp_path, newton, variant):
    x, bonds = tu.random_aggregate(14, seed=5)
    types = np.ones(len(x), int)
    lmp = start(new_lammps, tmp_path, x, bonds, types, newton=newton,
                with_configs=variant != "none", reverse=variant == "reversed")
    lmp.command("run 0")
    got = tu.lammps_topology(lmp)
    assert got == tu.expected_topology(bonds, types)
    v = fvec(lmp)
    assert v[:2] == [0.0, 0.0]
    assert v[2:6] == [len(got[k]) for k in ("bonds", "angles", "dihedrals", "impropers")]
    assert v[6] == len(bonds) and v[7] == 0
    # coordination number per atom
    coord = lmp.numpy.extract_fix("topo", 1, 1)
    ids = lmp.numpy.extract_atom("id")
    adj = famtopo.adjacency(bonds)
    for k in range(len(ids)):
        assert coord[k] == len(adj[int(ids[k])])


def test_setup_removes_configurations_the_bonds_do_not_imply(new_lammps, tmp_path):
    x, bonds = tu.random_aggregate(10, seed=2)
    types = np.ones(len(x), int)
    # the data file lists the configurations of a graph with one bond more and one less
    extra_bond = [(1, 10)] if (1, 10) not in bonds else [(2, 9)]
    wrong = sorted(set(bonds[1:]) | set(extra_bond))
    f = tmp_path / "in.data"
    tu.make_data(f, x, wrong, types, with_configs=True)
    # keep the configurations of `wrong` but the bonds of `bonds`
    from fam.datafile import read_data, write_data
    d = read_data(f)
    d.topo["bonds"] = [(1, a, b) for a, b in bonds]
    d.extra = dict(tu.EXTRA)
    write_data(f, d)
    lmp = new_lammps()
    lmp.commands_string(tu.deck(f, dt=TINY_DT, topo_args=NOCHECK))
    lmp.command("run 0")
    assert tu.lammps_topology(lmp) == tu.expected_topology(bonds, types)


# --------------------------------------------------------------------------- breaking


@pytest.mark.parametrize("newton", ["on", "off"])
def test_dimer_pulled_past_ycr_breaks(new_lammps, tmp_path, newton):
    x = np.array([[0.0, 0.0, 0.0], [tu.D_P, 0.0, 0.0]])
    lmp = start(new_lammps, tmp_path, x, [(1, 2)], [1, 1], newton=newton, dt=1e-4)
    v = lmp.numpy.extract_atom("v")
    ids = lmp.numpy.extract_atom("id")
    for k in range(2):
        v[k, 0] = -50.0 if ids[k] == 1 else 50.0   # pulled apart at 100 m/s
    lmp.command("run 0")
    assert fvec(lmp)[2] == 1
    lmp.command("run 4000")
    r = abs(lmp.numpy.extract_atom("x")[0, 0] - lmp.numpy.extract_atom("x")[1, 0])
    assert r > tu.Y_CR
    vec = fvec(lmp)
    assert vec[0] == 1 and vec[1] == 0 and vec[2] == 0 and vec[6] == 0
    assert lmp.extract_global("nbonds") == 0
    assert tu.lammps_topology(lmp)["bonds"] == []
    coord = lmp.numpy.extract_fix("topo", 1, 1)
    assert list(coord[:2]) == [0.0, 0.0]


@pytest.mark.parametrize("newton", ["on", "off"])
def test_broken_bond_takes_every_configuration_built_on_it(new_lammps, tmp_path, newton):
    # centre 2 with neighbours 1, 3, 5; chain 3-4; 4-6; 5-7
    pos = {1: (-20, 0, 0), 2: (0, 0, 0), 3: (12, 16, 0), 4: (32, 16, 0), 5: (0, -12, 16),
           6: (32, 36, 0), 7: (0, -12, 36)}
    x = np.array([pos[k] for k in range(1, 8)], float)
    bonds = [(1, 2), (2, 3), (3, 4), (2, 5), (4, 6), (5, 7)]
    types = np.ones(7, int)
    lmp = start(new_lammps, tmp_path, x, bonds, types, newton=newton, with_configs=True)
    lmp.command("run 0")
    assert tu.lammps_topology(lmp) == tu.expected_topology(bonds, types)
    # pull 3, 4, 6 away from 2 by 0.2 nm: bond 2-3 exceeds y_cr, nothing else changes
    x2 = x.copy()
    d = (x[2] - x[1]) / np.linalg.norm(x[2] - x[1])
    for k in (2, 3, 5):
        x2[k] += 0.2 * d
    set_positions(lmp, x2)
    zero_velocities(lmp)
    lmp.command("run 1")
    left = [b for b in bonds if b != (2, 3)]
    got = tu.lammps_topology(lmp)
    assert got == tu.expected_topology(left, types)
    assert all(not ({2, 3} <= set(t[1:])) or False for t in got["angles"])
    assert fvec(lmp)[:3] == [1.0, 0.0, 5.0]


# --------------------------------------------------------------------------- creation


@pytest.mark.parametrize("newton", ["on", "off"])
def test_contact_creates_bond_and_its_configurations(new_lammps, tmp_path, newton):
    # two chains 1-2-3 and 4-5-6; 3 and 4 brought to contact
    x = np.array([[0, 0, 0], [20, 0, 0], [30, 17.32050807568877, 0],
                  [30, 17.32050807568877 + 20.5, 0], [50, 37.82, 0], [50, 57.82, 0]], float)
    bonds = [(1, 2), (2, 3), (4, 5), (5, 6)]
    types = np.ones(6, int)
    lmp = start(new_lammps, tmp_path, x, bonds, types, newton=newton)
    lmp.command("run 0")
    x2 = x.copy()
    x2[3:] -= np.array([0.0, 0.6, 0.0])  # 3-4 distance 19.9 < r0
    set_positions(lmp, x2)
    lmp.command("run 1")
    new = sorted(bonds + [(3, 4)])
    got = tu.lammps_topology(lmp)
    assert got == tu.expected_topology(new, types)
    assert len(got["dihedrals"]) == 3   # 1-2-3-4, 2-3-4-5, 3-4-5-6
    assert fvec(lmp)[:3] == [0.0, 1.0, 5.0]


@pytest.mark.parametrize("newton", ["on", "off"])
@pytest.mark.parametrize("ring", [3, 4, 6])
def test_ring_closure_creates_no_duplicates(new_lammps, tmp_path, newton, ring):
    # regular polygon of side 20 with one side open by 0.6 nm, plus a tail at atom 1
    n = ring
    R = tu.D_P / (2 * np.sin(np.pi / n))
    ang = 2 * np.pi * np.arange(n) / n
    x = np.column_stack([R * np.cos(ang), R * np.sin(ang), np.zeros(n)])
    x[n - 1] = x[0] + (x[n - 1] - x[0]) * (tu.D_P + 0.6) / tu.D_P  # open the n-1 -- 0 side
    tail = x[0] + np.array([0, 0, tu.D_P])
    x = np.vstack([x, tail])
    bonds = [(k, k + 1) for k in range(1, n)] + [(1, n + 1)]
    types = np.ones(n + 1, int)
    lmp = start(new_lammps, tmp_path, x, bonds, types, newton=newton)
    lmp.command("run 0")
    x2 = x.copy()
    x2[n - 1] = x[0] + (x[n - 1] - x[0]) * (tu.D_P - 0.05) / (tu.D_P + 0.6)
    set_positions(lmp, x2)
    lmp.command("run 1")
    closed = sorted(bonds + [(1, n)])
    got = tu.lammps_topology(lmp)
    for key, rows in got.items():
        assert len(rows) == len(set(rows)), f"duplicate {key}"
        assert len({r[1:] for r in rows}) == len(rows), f"same {key} with two types"
    assert got == tu.expected_topology(closed, types)


@pytest.mark.parametrize("search", ["pairlist", "own"])
@pytest.mark.parametrize("newton", ["on", "off"])
@pytest.mark.parametrize("seed", [11, 12, 13])
def test_random_breaks_and_creations_match_enumeration(new_lammps, tmp_path, newton, seed,
                                                       search):
    rng = np.random.default_rng(seed)
    xa, bonds = tu.random_aggregate(12, seed=seed)
    x, bonds, types = with_wall(xa, bonds, seed)
    lmp = start(new_lammps, tmp_path, x, bonds, types, newton=newton, with_configs=True,
                search=search, topo_args="listcheck yes")
    lmp.command("run 0")
    assert tu.lammps_topology(lmp) == tu.expected_topology(bonds, types)
    nagg = len(xa)
    wall_top = x[nagg:, 2].max() + 0.5 * tu.D_S
    broken = formed = 0
    for _ in range(6):
        for _try in range(200):
            x2 = x.copy()
            k = int(rng.integers(nagg))
            if rng.random() < 0.25:          # onto the wall
                w = int(rng.integers(nagg, len(x)))
                d = np.array([*rng.uniform(-0.25, 0.25, size=2), 1.0])
                d /= np.linalg.norm(d)
                x2[k] = x[w] + rng.uniform(0.95, 0.999) * tu.R0_WALL * d
            else:                             # into contact with another particle
                q = int(rng.integers(nagg))
                if q == k:
                    continue
                d = rng.normal(size=3)
                d /= np.linalg.norm(d)
                x2[k] = x[q] + rng.uniform(0.9, 0.999) * tu.D_P * d
                if x2[k, 2] < wall_top + 0.5 * tu.D_P + 0.5:
                    continue                  # would sink into the wall
            if tu.margin_ok(x2, types, bonds):
                break
        else:
            pytest.fail("no admissible random move found")
        new = tu.contact_bonds(x2, types, bonds)
        set_positions(lmp, x2)
        zero_velocities(lmp)
        lmp.command("run 1")
        got = tu.lammps_topology(lmp)
        assert got == tu.expected_topology(new, types)
        broken += len(set(bonds) - set(new))
        formed += len(set(new) - set(bonds))
        vec = fvec(lmp)
        assert vec[0] == broken and vec[1] == formed
        assert vec[2:6] == [len(got[kk]) for kk in ("bonds", "angles", "dihedrals", "impropers")]
        nww = sum(1 for a, b in new if (types[a - 1] == 2) != (types[b - 1] == 2))
        assert vec[6] == len(new) - nww and vec[7] == nww
        x, bonds = x2, new
    assert broken > 0 and formed > 0


def test_wallconfig_no_skips_wall_configurations(new_lammps, tmp_path):
    xa, bonds = tu.random_aggregate(8, seed=4)
    x, bonds, types = with_wall(xa, bonds, 4)
    lmp = start(new_lammps, tmp_path, x, bonds, types, topo_args="wallconfig no")
    lmp.command("run 0")
    # drop the lowest aggregate particle onto the wall so it touches several wall spheres
    k = int(np.argmin(xa[:, 2]))
    wall_top = x[len(xa):, 2].max() + tu.D_S / 2
    x2 = x.copy()
    x2[k, 2] = wall_top + tu.D_P / 2 - 0.3
    assert tu.margin_ok(x2, types, bonds)
    new = tu.contact_bonds(x2, types, bonds)
    assert any(types[b - 1] == 2 for _, b in new)
    set_positions(lmp, x2)
    lmp.command("run 1")
    assert tu.lammps_topology(lmp) == tu.expected_topology(new, types, wallconfig=False)


# --------------------------------------------------------------------------- references


@pytest.mark.parametrize("newton", ["on", "off"])
@pytest.mark.parametrize("seed", [7, 8])
def test_references_of_new_configurations_equal_geometry_at_creation(new_lammps, tmp_path,
                                                                     newton, seed):
    rng = np.random.default_rng(seed)
    x0, bonds = tu.random_aggregate(10, seed=seed)
    types = np.ones(len(x0), int)
    coeffs = {"k_b": 300.0, "k_ub": 1.0, "k_t": 200.0, "k_p": 100.0}
    lmp = start(new_lammps, tmp_path, x0, bonds, types, with_configs=True, coeffs=coeffs,
                newton=newton)
    lmp.command("run 0")   # styles capture the references of the data file's configurations
    old = tu.expected_topology(bonds, types)
    # bring a leaf into contact with another particle: new tees/torsions/inversions
    deg = {a: 0 for a in range(1, len(x0) + 1)}
    for a, b in bonds:
        deg[a] += 1
        deg[b] += 1
    for _try in range(500):
        k = int(rng.integers(len(x0)))
        q = int(rng.integers(len(x0)))
        if k == q or famtopo.canonical_bond(k + 1, q + 1) in bonds:
            continue
        d = rng.normal(size=3)
        d /= np.linalg.norm(d)
        x1 = x0.copy()
        x1[k] = x0[q] + 0.995 * tu.D_P * d
        new = tu.contact_bonds(x1, types, bonds)
        if tu.margin_ok(x1, types, bonds) and len(set(new) - set(bonds)) >= 1:
            break
    set_positions(lmp, x1)
    zero_velocities(lmp)
    lmp.command("run 1")
    now = tu.lammps_topology(lmp)
    assert now == tu.expected_topology(new, types)
    # then deform everything a little and compare energies with the numpy reference
    x2 = x1 + rng.normal(scale=0.3, size=x1.shape)
    set_positions(lmp, x2)
    lmp.command("run 0")
    e = {k: lmp.get_thermo(k) for k in ("eangle", "edihed", "eimp")}
    idx = lambda rows: np.array([r[1:] for r in rows], int).reshape(len(rows), -1) - 1  # noqa
    topo = {k: idx(now[k]) for k in ("angles", "dihedrals", "impropers")}
    ref_old = famref.reference_values(x0, topo)
    ref_new = famref.reference_values(x1, topo)
    refs = {}
    for key in ("angles", "dihedrals", "impropers"):
        survived = np.array([r in set(old[key]) for r in now[key]], bool)
        assert (~survived).any() or key == "impropers"
        refs[key] = np.where(survived.reshape(-1, *([1] * (ref_old[key].ndim - 1))),
                             ref_old[key], ref_new[key])
    refs = famref.capture_unset(x2, topo, refs)
    ea, _ = famref.angle_energy_forces(x2, topo["angles"], coeffs["k_b"], coeffs["k_ub"],
                                       refs["angles"][:, 0], refs["angles"][:, 1])
    ed, _ = famref.dihedral_energy_forces(x2, topo["dihedrals"], coeffs["k_t"], refs["dihedrals"])
    ei, _ = famref.improper_energy_forces(x2, topo["impropers"], coeffs["k_p"], refs["impropers"])
    assert e["eangle"] == pytest.approx(ea, rel=1e-9)
    assert e["edihed"] == pytest.approx(ed, rel=1e-9, abs=1e-12)
    assert e["eimp"] == pytest.approx(ei, rel=1e-9, abs=1e-12)
    # had the new configurations taken their references later (at x2), the energy would
    # differ: the test can fail
    ref_x2 = famref.reference_values(x2, topo)
    survived = np.array([r in set(old["angles"]) for r in now["angles"]], bool)[:, None]
    wrong = np.where(survived, ref_old["angles"], ref_x2["angles"])
    ea_wrong, _ = famref.angle_energy_forces(x2, topo["angles"], coeffs["k_b"], coeffs["k_ub"],
                                             wrong[:, 0], wrong[:, 1])
    assert abs(ea_wrong - ea) > 1e-6 * abs(ea)


# --------------------------------------------------------------------------- special, output


# which sections LAMMPS's Special::build() stores: 1-3 unless all 1-3 and 1-4 weights are 1,
# 1-4 unless its weights are 1 (coul weights default to 0 with "lj" alone)
@pytest.mark.parametrize("weights, build13, build14", [
    ("lj 0 1 1", True, True), ("lj/coul 0 1 1", False, False),
    ("lj/coul 0 0 1", True, False), ("lj/coul 0 0 0", True, True)])
def test_special_lists_follow_the_bond_graph(new_lammps, tmp_path, weights, build13, build14):
    rng = np.random.default_rng(3)
    x, bonds = tu.random_aggregate(12, seed=21)
    types = np.ones(len(x), int)
    f = tmp_path / "in.data"
    tu.make_data(f, x, bonds, types, with_configs=False)
    lmp = new_lammps()
    lmp.commands_string(tu.deck(f, dt=TINY_DT, topo_args=NOCHECK).replace(
        "special_bonds lj 0 1 1", f"special_bonds {weights}"))
    lmp.command("run 0")
    changed = 0
    for _ in range(3):
        k, q = rng.choice(len(x), 2, replace=False)
        d = rng.normal(size=3)
        x2 = x.copy()
        x2[k] = x[q] + 0.99 * tu.D_P * d / np.linalg.norm(d)
        if not tu.margin_ok(x2, types, bonds):
            continue
        new = tu.contact_bonds(x2, types, bonds)
        changed += len(set(new) ^ set(bonds))
        bonds = new
        set_positions(lmp, x2)
        zero_velocities(lmp)
        lmp.command("run 1")
        x = x2
    assert changed > 0
    adj = famtopo.adjacency(bonds)
    ids = lmp.numpy.extract_atom("id")
    nspecial = lmp.extract_atom("nspecial")
    special = lmp.extract_atom("special")
    for k in range(len(ids)):
        t = int(ids[k])
        s12 = set(adj[t])
        s13 = {c for b in s12 for c in adj[b]} - s12 - {t} if build13 else set()
        raw13 = {c for b in s12 for c in adj[b]} - {t}
        s14 = ({d for c in raw13 for d in adj[c]} - s12 - s13 - {t}) if build14 else set()
        n0, n1, n2 = (int(nspecial[k][c]) for c in range(3))
        lst = [int(special[k][c]) for c in range(n2)]
        assert n0 == len(s12) and set(lst[:n0]) == s12
        assert set(lst[n0:n1]) == s13 and n1 - n0 == len(s13)
        assert set(lst[n1:n2]) == s14 and n2 - n1 == len(s14)
    # and exactly what LAMMPS's own Special::build() makes of the bonds
    mine = [(int(nspecial[k][0]), int(nspecial[k][1]), int(nspecial[k][2]),
             [int(special[k][c]) for c in range(int(nspecial[k][2]))]) for k in range(len(ids))]
    lmp.command(f"special_bonds {weights}")
    nspecial = lmp.extract_atom("nspecial")
    special = lmp.extract_atom("special")
    for k, (n0, n1, n2, lst) in enumerate(mine):
        assert (int(nspecial[k][0]), int(nspecial[k][1]), int(nspecial[k][2])) == (n0, n1, n2)
        theirs = [int(special[k][c]) for c in range(n2)]
        for a, b in ((0, n0), (n0, n1), (n1, n2)):
            assert sorted(theirs[a:b]) == sorted(lst[a:b])


def test_counters_and_references_survive_restart(new_lammps, tmp_path):
    # 1-2 stretched past y_cr breaks, 3 touches 1 and 4 (new tees/torsion with references)
    x = np.array([[0.0, 0.0, 0.0], [tu.D_P + 0.2, 0.0, 0.0], [0.0, 19.9, 0.0],
                  [15.0, 32.0, 0.0], [15.0, 50.0, 8.717797887081348]])
    coeffs = {"k_b": 300.0, "k_ub": 1.0, "k_t": 200.0, "k_p": 100.0}
    lmp = start(new_lammps, tmp_path, x, [(1, 2), (4, 5)], [1] * 5, coeffs=coeffs)
    lmp.command("run 1")
    vec = fvec(lmp)
    assert vec[:2] == [1.0, 2.0]
    topo = tu.lammps_topology(lmp)
    assert topo["bonds"] == [(1, 1, 3), (1, 3, 4), (1, 4, 5)]
    x2 = x + np.random.default_rng(1).normal(scale=0.5, size=x.shape)
    set_positions(lmp, x2)
    lmp.command("run 0")
    e = [lmp.get_thermo(k) for k in ("eangle", "edihed")]
    assert min(e) > 1e-6
    rst = tmp_path / "t.restart"
    lmp.command(f"write_restart {rst}")
    lmp2 = new_lammps()
    cmds = tu.deck(rst, dt=TINY_DT, coeffs=coeffs, topo_args=NOCHECK).replace(f"read_data {rst}",
                                                           f"read_restart {rst}")
    cmds = "\n".join(line for line in cmds.splitlines()
                     if not line.startswith(("units", "atom_style", "boundary", "newton",
                                             "atom_modify")))
    lmp2.commands_string(cmds)
    lmp2.command("run 0")
    assert fvec(lmp2) == vec
    assert tu.lammps_topology(lmp2) == topo
    e2 = [lmp2.get_thermo(k) for k in ("eangle", "edihed")]
    assert e2 == pytest.approx(e, rel=1e-12)


# --------------------------------------------------------------------------- errors


def _error_message(new_lammps, tmp_path, edit, x=None, bonds=None, extra=None, run="run 1"):
    x = np.array([[0.0, 0.0, 0.0], [20.0, 0.0, 0.0], [40.0, 0.0, 0.0], [10.0, 17.0, 0.0]]) \
        if x is None else x
    bonds = [(1, 2), (2, 3)] if bonds is None else bonds
    f = tmp_path / "in.data"
    tu.make_data(f, x, bonds, np.ones(len(x), int), extra=extra)
    lmp = new_lammps()
    cmds = edit(tu.deck(f, dt=TINY_DT)).replace("fam/topology 1 ", f"fam/topology 1 {NOCHECK} ", 1)
    with pytest.raises(Exception) as err:
        lmp.commands_string(cmds + run + "\n")
    return str(err.value)


@pytest.mark.parametrize("edit, message", [
    (lambda s: s.replace("fam/topology 1 ", "fam/topology 0 "), "Nevery"),
    (lambda s: s.replace("fam/topology 1 ", "fam/topology 1 bogus 1"), "unknown keyword bogus"),
    (lambda s: s.replace("fam/topology 1 ", "fam/topology 1 bondtypes 1 3 1"), "out of range"),
    (lambda s: s.replace("fam/topology 1 ", "fam/topology 1 bondtypes 1 1 7"), "bond type 7"),
    (lambda s: s.replace(f"comm_modify cutoff {tu.COMM_CUT}", "comm_modify cutoff 30"),
     "comm_modify cutoff"),
    (lambda s: s.replace(f"pair_style zero {tu.PAIR_CUT}", "pair_style zero 15"),
     "pair_style zero"),
    (lambda s: s.replace("special_bonds lj 0 1 1", "special_bonds lj 1 1 1"), "1-2 weights"),
    (lambda s: s.replace("special_bonds lj 0 1 1", "special_bonds lj 0 1 1 angle yes"),
     "angle/dihedral"),
    (lambda s: s.replace("fam/topology 1 ", "fam/topology 1 angletypes 1 5"), "angle type 5"),
    (lambda s: s.replace("neigh_modify every 1 delay 0 check yes",
                         "neigh_modify every 1 delay 0 check yes exclude type 1 1"),
     "exclude type 1 1"),
    (lambda s: s.replace("fam/topology 1 ", "fam/topology 1 neighcheck nosuchgroup "),
     "group nosuchgroup does not exist"),
    (tu.without_pair_style, "requires the neighcheck keyword or a pair style"),
    (lambda s: s.replace("fam/topology 1 ", "fam/topology 1 fullrebuild no ").replace(
        f"pair_style zero {tu.PAIR_CUT}\npair_coeff * *",
        f"pair_style lj/cut {tu.PAIR_CUT}\npair_coeff * * 0.0 1.0"),
     "fullrebuild no requires pair_style zero"),
])
def test_bad_input_gives_clear_error(new_lammps, tmp_path, edit, message):
    assert message in _error_message(new_lammps, tmp_path, edit)


def test_bond_style_must_be_fam(new_lammps, tmp_path):
    assert "bond_style fam" in _error_message(new_lammps, tmp_path, tu.with_harmonic_bonds)


@pytest.mark.parametrize("kind, keyword", [("bond", "extra/bond/per/atom"),
                                           ("angle", "extra/angle/per/atom"),
                                           ("special", "extra/special/per/atom")])
def test_capacity_overflow_names_the_keyword(new_lammps, tmp_path, kind, keyword):
    # atom 4 touches atoms 1, 2 and 3 at once
    x = np.array([[0.0, 0.0, 0.0], [20.0, 0.0, 0.0], [40.0, 0.0, 0.0], [20.0, 19.0, 0.0]])
    bonds = [(1, 2), (2, 3)]
    extra = dict(tu.EXTRA)
    extra[f"extra {kind} per atom"] = 0
    msg = _error_message(new_lammps, tmp_path, lambda s: s, x=x, bonds=bonds, extra=extra)
    assert keyword in msg


# --------------------------------------------------------------------------- keywords


@pytest.mark.parametrize("args, broken, formed", [("", 1, 1), ("break no", 0, 1),
                                                  ("create no", 1, 0),
                                                  ("bondtypes 1 2 2", 1, 0)])
def test_break_and_create_keywords(new_lammps, tmp_path, args, broken, formed):
    # 1-2 stretched past y_cr, 1-3 in contact
    x = np.array([[0.0, 0.0, 0.0], [tu.D_P + 0.2, 0.0, 0.0], [0.0, 19.9, 0.0]])
    lmp = start(new_lammps, tmp_path, x, [(1, 2)], [1, 1, 1], topo_args=args)
    lmp.command("run 1")
    bonds = [b[1:] for b in tu.lammps_topology(lmp)["bonds"]]
    assert ((1, 2) not in bonds) == bool(broken)
    assert ((1, 3) in bonds) == bool(formed)
    assert fvec(lmp)[:2] == [float(broken), float(formed)]


def with_movers(new_lammps, tmp_path, x, bonds, types, movers, search, dt, topo_group):
    """An instance where only the atoms ``movers`` (IDs) are integrated (group movers), fix
    fam/topology on ``topo_group`` with contacts from the pair lists or (search "own") from
    its own search with ``neighcheck movers``."""
    f = tmp_path / "in.data"
    tu.make_data(f, x, bonds, types, with_configs=False)
    lmp = new_lammps()
    text = tu.deck(f, topo_args=None, integrate=False, dt=dt)
    if search == "own":
        text = tu.without_pair_style(text)
    lmp.commands_string(text)
    lmp.command(f"group movers id {movers}")
    lmp.command(f"fix topo {topo_group} fam/topology 1 {NOCHECK}"
                + (" neighcheck movers" if search == "own" else ""))
    lmp.command("fix nve movers nve")
    return lmp


@pytest.mark.parametrize("search", ["pairlist", "own"])
def test_contacts_of_atoms_that_never_move(new_lammps, tmp_path, search):
    """Atoms outside the neighcheck group never move: the own search still finds their
    contacts with moving atoms at every build and the contacts between two of them at
    set-up, as the pair lists do (1-2 bonded dimer of movers; 5 static, touching 1; 3-4 two
    static atoms in contact, far away)."""
    x = np.array([[0.0, 0.0, 0.0], [tu.D_P, 0.0, 0.0], [100.0, 0.0, 0.0],
                  [100.0 + 0.99 * tu.D_P, 0.0, 0.0], [0.0, 0.99 * tu.D_P, 0.0]])
    lmp = with_movers(new_lammps, tmp_path, x, [(1, 2)], [1] * 5, "1 2", search, TINY_DT,
                      "agg")
    lmp.command("run 1")
    bonds = [b[1:] for b in tu.lammps_topology(lmp)["bonds"]]
    assert sorted(bonds) == [(1, 2), (1, 5), (3, 4)]
    assert fvec(lmp)[:2] == [0.0, 2.0]


@pytest.mark.parametrize("search", ["pairlist", "own"])
def test_wall_contact_found_after_a_flight_from_far_away(new_lammps, tmp_path, search):
    """A mover that starts farther from the wall than any candidate cutoff (the own search
    then skips the wall's cells, which are sized by the shorter wall-bond r0) and flies onto
    a wall sphere bonds to it at the step the pair list finds (mover 1 at 5 r0 above wall
    sphere 2, 3 and 4 wall spheres beside it that it never reaches)."""
    z0 = 5.0 * tu.R0_WALL
    x = np.array([[0.0, 0.0, z0], [0.0, 0.0, 0.0], [3 * tu.D_S, 0.0, 0.0],
                  [0.0, 3 * tu.D_S, 0.0]])
    lmp = with_movers(new_lammps, tmp_path, x, [], [1, 2, 2, 2], "1", search, 1e-3, "all")
    lmp.command("velocity movers set 0 0 -100 units box")
    # 1e-3 ns x 100 nm/ns = 0.1 nm per step: contact at z = R0_WALL after 4 r0 / 0.1 steps
    steps = int(np.ceil((z0 - tu.R0_WALL) / 0.1))
    lmp.command(f"run {steps - 2}")
    assert lmp.extract_global("nbonds") == 0
    lmp.command("run 4")
    bonds = [b for b in tu.lammps_topology(lmp)["bonds"]]
    assert bonds == [(2, 1, 2)]
    assert fvec(lmp)[:2] == [0.0, 1.0]


@pytest.mark.parametrize("newton", ["on", "off"])
def test_event_next_to_a_turned_off_bond(new_lammps, tmp_path, newton):
    """A turned-off bond (type < 0) on an atom touched by an event: the topology lists are
    then rebuilt by LAMMPS (the patch does not guess its list builder); the new contact
    bond forms and the turned-off bond stays in the graph."""
    x = np.array([[0.0, 0.0, 0.0], [tu.D_P, 0.0, 0.0], [2 * tu.D_P, 0.0, 0.0],
                  [0.0, 0.99 * tu.D_P, 0.0]])
    lmp = start(new_lammps, tmp_path, x, [(1, 2), (2, 3)], [1] * 4, newton=newton,
                topo_args="listcheck yes")
    lmp.command("group pair23 id 2 3")
    lmp.command("delete_bonds pair23 bond 1")
    lmp.command("run 1")
    # (write_data writes |type|: the turned-off bond appears as type 1)
    bonds = sorted(tu.lammps_topology(lmp)["bonds"])
    assert bonds == [(1, 1, 2), (1, 1, 4), (1, 2, 3)]
    assert fvec(lmp)[:2] == [0.0, 1.0]


def test_nevery_checks_only_every_n_steps(new_lammps, tmp_path):
    x = np.array([[0.0, 0.0, 0.0], [tu.D_P + 0.2, 0.0, 0.0]])
    lmp = start(new_lammps, tmp_path, x, [(1, 2)], [1, 1], topo_args="", dt=TINY_DT)
    lmp.command("unfix topo")
    lmp.command(f"fix topo agg fam/topology 5 {NOCHECK}")
    lmp.command("run 4")
    assert fvec(lmp)[0] == 0.0 and lmp.extract_global("nbonds") == 1
    lmp.command("run 1")
    assert fvec(lmp)[0] == 1.0 and lmp.extract_global("nbonds") == 0
