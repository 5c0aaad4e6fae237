"""Fragment analysis (fam.analysis) on constructed data files with known answers."""

from __future__ import annotations

import json
import subprocess
import sys

import networkx as nx
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fam.analysis import (FragmentAnalysis, State, analyze_files, analyze_state, fragment_labels,
                          open_universe, radius_of_gyration, state_from_datafile)
from fam.datafile import DataFile, write_data

D = 5.0  # particle diameter used in the constructed files (nm)


def make_file(path, x, bonds, wall=None, v=None, box=None):
    """Write aggregate positions ``x`` (+ optional wall positions) with ``bonds`` (type, a, b)."""
    x = np.asarray(x, dtype=float)
    n = len(x)
    wall = np.zeros((0, 3)) if wall is None else np.asarray(wall, dtype=float)
    allx = np.vstack([x, wall])
    m = len(allx)
    if box is None:
        lo, hi = allx.min(axis=0) - 3 * D, allx.max(axis=0) + 3 * D
        box = np.stack([lo, hi], axis=1)
    vel = None
    if v is not None:
        vel = np.vstack([np.asarray(v, dtype=float), np.zeros((len(wall), 3))])
    d = DataFile(ids=np.arange(1, m + 1), mol=np.array([1] * n + [2] * len(wall)),
                 types=np.array([1] * n + [2] * len(wall)), x=allx, box=np.asarray(box),
                 masses={1: 0.17, 2: 0.0027}, velocities=vel, topo={"bonds": list(bonds)})
    write_data(path, d)
    return path


def chain(n):
    return np.array([[k * D, 0.0, 10.0] for k in range(n)])


def chain_bonds(n):
    return [(1, k, k + 1) for k in range(1, n)]


@pytest.fixture(params=["mdanalysis", "fam"])
def engine(request):
    return request.param


def test_chain_cut_in_two(tmp_path, engine):
    n = 6
    f0 = make_file(tmp_path / "c0.data", chain(n), chain_bonds(n))
    cut = [b for b in chain_bonds(n) if b[1:] != (2, 3)]          # break bond 2-3
    x1 = chain(n)
    x1[2:] += [0.0, 0.0, 3.0]                                     # move the second piece
    f1 = make_file(tmp_path / "c1.data", x1, cut)
    r = analyze_files(f1, f0, engine=engine)
    assert r["n_particles"] == 6
    assert r["n_fragments"] == 2
    assert r["fragment_sizes"] == [4, 2]
    # R_g of a straight chain of k spheres with spacing D: D sqrt((k^2 - 1) / 12)
    rg4, rg2, rg6 = (D * np.sqrt((k * k - 1) / 12) for k in (4, 2, 6))
    assert r["rg_mean"] == pytest.approx((rg4 + rg2) / 2, rel=1e-12)
    assert r["rg0"] == pytest.approx(rg6, rel=1e-12)
    assert r["rg_ratio"] == pytest.approx((rg4 + rg2) / 2 / rg6, rel=1e-12)
    assert r["zeta0"] == pytest.approx(2 * 5 / 6)
    assert r["zeta"] == pytest.approx(2 * 4 / 6)
    assert r["zeta_ratio"] == pytest.approx(4 / 5)
    assert (r["bonds_broken"], r["bonds_formed"]) == (1, 0)
    assert r["regime"] == "fragmented"
    assert r["n_wall_bonded"] == 0
    assert [f["ids"] for f in r["fragments"]] == [[3, 4, 5, 6], [1, 2]]


def test_monomer_has_zero_rg(tmp_path, engine):
    x = chain(3)
    f0 = make_file(tmp_path / "m0.data", x, chain_bonds(3))
    x1 = x.copy()
    x1[0] -= [2 * D, 0, 0]
    f1 = make_file(tmp_path / "m1.data", x1, [(1, 2, 3)])          # particle 1 knocked off
    r = analyze_files(f1, f0, engine=engine)
    assert r["fragment_sizes"] == [2, 1]
    mono = r["fragments"][1]
    assert mono["ids"] == [1] and mono["rg"] == 0.0 and mono["n_bonds"] == 0
    assert r["rg_mean"] == pytest.approx(D / 4)                    # (D/2 + 0) / 2
    assert r["size_distribution"] == {"2": 1, "1": 1}
    assert r["regime"] == "fragmented"
    # a lone particle on its own: one fragment, zeta 0, R_g 0
    f2 = make_file(tmp_path / "m2.data", x[:1], [])
    r2 = analyze_files(f2, engine=engine)
    assert (r2["n_fragments"], r2["rg_mean"], r2["zeta"]) == (1, 0.0, 0.0)


def test_ring_closing_is_restructured_and_same_bonds_unchanged(tmp_path, engine):
    # square ring of 4: open chain 1-2-3-4 before, closing bond 4-1 after
    x = np.array([[0, 0, 10], [D, 0, 10], [D, D, 10], [0, D, 10]], dtype=float)
    f0 = make_file(tmp_path / "r0.data", x, chain_bonds(4))
    f1 = make_file(tmp_path / "r1.data", x, chain_bonds(4) + [(1, 4, 1)])
    r = analyze_files(f1, f0, engine=engine)
    assert r["n_fragments"] == 1 and r["fragment_sizes"] == [4]
    assert r["zeta"] == pytest.approx(2.0) and r["zeta0"] == pytest.approx(1.5)
    assert r["rg_mean"] == pytest.approx(D / np.sqrt(2))           # square of side D
    assert (r["bonds_broken"], r["bonds_formed"]) == (0, 1)
    assert r["regime"] == "restructured"
    # a ring that loses one bond is still one fragment (restructured, not fragmented)
    f2 = make_file(tmp_path / "r2.data", x, [(1, 1, 2), (1, 2, 3), (1, 4, 1)])
    r2 = analyze_files(f2, f1, engine=engine)
    assert r2["n_fragments"] == 1 and r2["regime"] == "restructured"
    assert (r2["bonds_broken"], r2["bonds_formed"]) == (1, 0)
    # identical bonds, moved atoms: unchanged
    f3 = make_file(tmp_path / "r3.data", x + 0.1, chain_bonds(4) + [(1, 4, 1)])
    assert analyze_files(f3, f1, engine=engine)["regime"] == "unchanged"


def test_fragment_bonded_to_wall(tmp_path, engine):
    n = 5
    x = chain(n)
    wall = np.array([[0.0, 0.0, 10.0 - 0.625 * D], [D, 0.0, 10.0 - 0.625 * D],
                     [4 * D, 0.0, 10.0 - 0.625 * D]])
    v = np.zeros((n, 3))
    v[3:] = [0.5, 0.0, 7.0]                                        # piece 4-5 flies away
    f0 = make_file(tmp_path / "w0.data", x, chain_bonds(n), wall=wall)
    # bonds: 1-2-3 stays and is bonded twice to the wall; 4-5 breaks away, unbonded
    bonds = [(1, 1, 2), (1, 2, 3), (1, 4, 5), (2, 1, n + 1), (2, n + 2, 2)]
    f1 = make_file(tmp_path / "w1.data", x, bonds, wall=wall, v=v)
    r = analyze_files(f1, f0, engine=engine)
    assert r["n_particles"] == n                                   # wall atoms excluded
    assert r["fragment_sizes"] == [3, 2]
    assert r["n_wall_bonds"] == 2 and r["n_wall_bonded"] == 1
    big, small = r["fragments"]
    assert big["wall_bonded"] and big["state"] == "deposited" and big["n_wall_bonds"] == 2
    assert not small["wall_bonded"] and small["state"] == "rebound"
    assert small["v_com"] == pytest.approx([0.5, 0.0, 7.0])
    assert r["n_rebound"] == 1 and r["rebound_particles"] == 2 and r["deposited_particles"] == 3
    assert r["zeta"] == pytest.approx(2 * 3 / n)                   # wall bonds do not count
    # wall recognised by molecule ID alone (type 1 wall atoms) gives the same answer
    d = state_from_datafile(f1, "fam")
    d.types = np.ones_like(d.types)
    r2 = analyze_state(d, state_from_datafile(f0, "fam"))
    assert r2["fragment_sizes"] == [3, 2] and r2["n_wall_bonded"] == 1


def test_periodic_fragment_is_unwrapped(tmp_path):
    # a 3-chain straddling the periodic x boundary of a 30 nm box, coordinates wrapped
    box = np.array([[0.0, 30.0], [0.0, 30.0], [0.0, 30.0]])
    x = np.array([[27.5, 5, 5], [2.5 - 30 + 30, 5, 5], [7.5, 5, 5]])   # 27.5 | 2.5, 7.5
    f = make_file(tmp_path / "p.data", x, chain_bonds(3), box=box)
    r = analyze_files(f, engine="fam")
    assert r["rg_mean"] == pytest.approx(D * np.sqrt(8 / 12))


def test_initial_final_mismatch_raises(tmp_path):
    f0 = make_file(tmp_path / "a.data", chain(3), chain_bonds(3))
    f1 = make_file(tmp_path / "b.data", chain(4), chain_bonds(4))
    with pytest.raises(ValueError, match="different aggregate particles"):
        analyze_files(f1, f0, engine="fam")


@settings(max_examples=60, deadline=None)
@given(st.integers(1, 40), st.floats(0.0, 0.2), st.integers(0, 2**31 - 1))
def test_fragments_match_networkx_and_rg_matches_numpy(n, p, seed):
    rng = np.random.default_rng(seed)
    x = rng.normal(scale=10.0, size=(n, 3))
    ids = rng.permutation(np.arange(1, n + 1) * 3)                # unsorted, non-contiguous ids
    pairs = [(int(ids[i]), int(ids[j])) for i in range(n) for j in range(i + 1, n)
             if rng.random() < p]
    g = nx.Graph()
    g.add_nodes_from(int(t) for t in ids)
    g.add_edges_from(pairs)
    comps = sorted((sorted(c) for c in nx.connected_components(g)), key=lambda c: (-len(c), c[0]))
    st_ = State(ids=ids, types=np.ones(n, int), x=x,
                bonds=np.array([(1, a, b) for a, b in pairs]).reshape(-1, 3))
    r = analyze_state(st_)
    assert r["n_fragments"] == nx.number_connected_components(g)
    assert r["fragment_sizes"] == [len(c) for c in comps]
    assert sorted(map(tuple, (f["ids"] for f in r["fragments"]))) == sorted(map(tuple, comps))
    where = {int(t): k for k, t in enumerate(ids)}
    rgs = []
    for f in r["fragments"]:
        xs = x[[where[t] for t in f["ids"]]]
        direct = np.sqrt(((xs - xs.mean(0)) ** 2).sum(1).mean())
        assert f["rg"] == pytest.approx(direct, rel=1e-12, abs=1e-12)
        rgs.append(direct)
    assert r["rg_mean"] == pytest.approx(np.mean(rgs), rel=1e-12, abs=1e-12)
    assert r["zeta"] == pytest.approx(2 * g.number_of_edges() / n)


def test_fragment_labels_order_and_rg_sphere_term():
    lab = fragment_labels(5, np.array([[3, 4], [2, 3]]))
    assert list(lab) == [1, 2, 0, 0, 0]                            # biggest first, then by index
    x = np.array([[0.0, 0, 0], [2.0, 0, 0]])
    assert radius_of_gyration(x) == pytest.approx(1.0)
    assert radius_of_gyration(x, sphere_radius=1.0) == pytest.approx(np.sqrt(1.6))


@pytest.mark.filterwarnings("ignore:Reader has no dt information")
def test_analysis_class_and_cli(tmp_path, root):
    n = 6
    f0 = make_file(tmp_path / "c0.data", chain(n), chain_bonds(n))
    f1 = make_file(tmp_path / "c1.data", chain(n), chain_bonds(n)[:2] + chain_bonds(n)[3:])
    fa = FragmentAnalysis(open_universe(f1), initial=open_universe(f0)).run(verbose=False)
    assert fa.results.n_fragments.tolist() == [2]
    assert fa.results.regime == ["fragmented"]
    assert fa.results.zeta_ratio[0] == pytest.approx(4 / 5)
    out = subprocess.run([sys.executable, "-m", "fam.cli", "analyze", str(f1), "--initial",
                          str(f0), "--json"], capture_output=True, text=True, check=True,
                         cwd=root)
    r = json.loads(out.stdout)
    for key in ("n_particles", "n_fragments", "fragment_sizes", "rg_mean", "rg_ratio", "zeta",
                "zeta0", "zeta_ratio", "regime", "n_wall_bonded"):
        assert key in r
    assert r["fragment_sizes"] == [3, 3] and r["regime"] == "fragmented"
    assert r["rg_mean"] == pytest.approx(D * np.sqrt(8 / 12))


def test_state_from_lammps_matches_datafile(tmp_path):
    """Arrays gathered from a running LAMMPS instance give the same observables as the file."""
    from fam.analysis import state_from_lammps
    from fam.lmp import prepare_environment

    prepare_environment()
    from lammps import lammps

    n = 5
    wall = np.array([[0.0, 0.0, 10.0 - 0.625 * D]])
    v = np.tile([0.0, 0.0, -3.0], (n, 1))
    f = make_file(tmp_path / "l.data", chain(n), [(1, 1, 2), (1, 2, 3), (1, 4, 5), (2, 1, 6)],
                  wall=wall, v=v, box=np.array([[-20.0, 40.0], [-20.0, 20.0], [0.0, 30.0]]))
    lmp = lammps(cmdargs=["-screen", "none", "-log", "none", "-nocite"])
    try:
        lmp.commands_list(["units nano", "atom_style molecular", "boundary p p f",
                           f"read_data {f}", "bond_style zero", "bond_coeff * 5.0"])
        r_l = analyze_state(state_from_lammps(lmp))
    finally:
        lmp.close()
    r_f = analyze_files(f, engine="fam")
    assert r_l == r_f
    assert r_l["fragment_sizes"] == [3, 2] and r_l["n_wall_bonded"] == 1
    assert r_l["fragments"][1]["state"] == "free"                  # moving towards the wall


def test_analysis_returns_exactly_the_observables_table(root):
    """fam.observables lists every key the analysis returns (one table for the analysis,
    the store's columns and the driver's row)."""
    from fam import observables
    from fam.analysis import analyze_files
    from fam.campaign.store import NAMES

    f = root / "inputs" / "aggregates" / "default.data"
    alone = analyze_files(f, engine="fam", include_fragments=False)
    assert set(alone) == set(observables.ANALYSIS)
    both = analyze_files(f, f, engine="fam", include_fragments=False)
    assert set(both) == set(observables.ANALYSIS) | set(observables.ANALYSIS_INITIAL)
    assert both["regime"] == "unchanged" and both["bonds_broken"] == 0
    assert [o.name for o in observables.COLUMNS] == [n for n in NAMES if n in observables.BY_NAME]
    row = observables.from_analysis(both)
    assert set(row) == {o.name for o in observables.COLUMNS if o.source != "fix topo"}
    # the docs show the table as generated, not a copy that can drift
    assert observables.markdown_table() in (root / "docs" / "campaign.md").read_text()


@settings(max_examples=40, deadline=None)
@given(st.integers(1, 300), st.floats(0.0, 0.05), st.integers(0, 2**31 - 1))
def test_fragment_labels_union_find_equals_sparse_search(n, p, seed):
    # small graphs are labelled by union-find, large ones by scipy: the labels must agree
    import fam.geometry as geometry

    rng = np.random.default_rng(seed)
    m = rng.binomial(n * (n - 1) // 2, p) if n > 1 else 0
    pairs = rng.integers(0, n, size=(m, 2))
    small = geometry.component_labels(n, pairs) if n <= geometry.SMALL_GRAPH else None
    saved = geometry.SMALL_GRAPH
    try:
        geometry.SMALL_GRAPH = -1                     # force the sparse search
        sparse = geometry.component_labels(n, pairs)
        geometry.SMALL_GRAPH = n                      # force union-find
        uf = geometry.component_labels(n, pairs)
    finally:
        geometry.SMALL_GRAPH = saved
    assert np.array_equal(uf, sparse)
    if small is not None:
        assert np.array_equal(small, sparse)


def test_split_bonds_sorts_pairs_and_names_the_bad_bond():
    from fam.analysis.fragments import split_bonds

    ids = np.array([7, 3, 9, 5])
    wall = np.array([False, False, True, True])
    agg, walls = split_bonds([(1, 7, 3), (0, 3, 9), (2, 9, 7), (1, 3, 7)], ids, wall)
    assert agg == {(3, 7)} and walls == {(7, 9)}        # type 0 dropped, duplicates merged
    with pytest.raises(ValueError, match="bond 3-4 names an atom"):
        split_bonds([(1, 7, 3), (1, 3, 4), (1, 3, 3)], ids, wall)
    with pytest.raises(ValueError, match="self-bond on atom 3"):
        split_bonds([(1, 7, 3), (1, 3, 3), (1, 9, 5)], ids, wall)
    with pytest.raises(ValueError, match="wall-wall bond 9-5"):
        split_bonds([(1, 9, 5), (1, 3, 3)], ids, wall)
    with pytest.raises(ValueError, match="bond 7-3 names an atom"):    # no atoms at all
        split_bonds([(1, 7, 3)], np.array([], dtype=int), np.array([], dtype=bool))
