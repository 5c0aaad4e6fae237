"""Self-consistency of the numpy reference (python/fam/reference.py), no LAMMPS needed.

Forces against central finite differences of each style's energy, independent closed forms of
the energies (atan2 dihedral, arcsin inversion), invariance under rigid motion, symmetry of
the atom orderings, the collinear/coplanar switch and the damping forces.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import forcecase as fc
from fam import reference as ref

CASES = fc.random_cases(seed=11, count=24) + fc.degenerate_cases()
IDS = [c.name for c in CASES]


def style_energy_forces(style, x, topo, coeffs, refs):
    e, f = ref.total_energy_forces(x, topo, {style: coeffs[style]}, refs)
    return e[style], f[style]


def fd_forces(energy, x, h):
    """-dE/dx by fourth-order central differences with step h (nm)."""
    g = np.zeros_like(x)
    for i in range(x.shape[0]):
        for d in range(3):
            e = []
            for step in (-2, -1, 1, 2):
                y = x.copy()
                y[i, d] += step * h
                e.append(energy(y))
            g[i, d] = (e[0] - 8.0 * e[1] + 8.0 * e[2] - e[3]) / (12.0 * h)
    return -g


@pytest.mark.parametrize("case", CASES, ids=IDS)
@pytest.mark.parametrize("style", ref.STYLES)
def test_forces_are_minus_gradient(case, style):
    topo = case.topology()
    refs = ref.reference_values(case.x0, topo)
    coeffs = fc.UNITISH
    e, f = style_energy_forces(style, case.x1, topo, coeffs, refs)
    assert np.isfinite(e) and np.all(np.isfinite(f))
    num = fd_forces(lambda y: style_energy_forces(style, y, topo, coeffs, refs)[0],
                    case.x1, h=1e-4)
    # FD round-off is about 1e-9 pN for these energies (about 1e2 zJ, h = 1e-4 nm)
    assert np.linalg.norm(num - f) < 1e-7 * np.linalg.norm(f) + 1e-8


@pytest.mark.parametrize("case", CASES[:12], ids=IDS[:12])
def test_capture_geometry_is_equilibrium(case):
    """Angle, torsion and inversion energies and forces vanish where the references were taken."""
    topo = case.topology()
    refs = ref.reference_values(case.x0, topo)
    for style in ("angle", "dihedral", "improper"):
        e, f = style_energy_forces(style, case.x0, topo, fc.UNITISH, refs)
        assert abs(e) < 1e-20
        assert np.abs(f).max() < 1e-9


@pytest.mark.parametrize("case", CASES[:12], ids=IDS[:12])
def test_rigid_motion(case):
    """Energies invariant, forces co-rotate, net force and net torque vanish."""
    topo = case.topology()
    refs = ref.reference_values(case.x0, topo)
    rot = Rotation.random(random_state=3).as_matrix()
    shift = np.array([13.0, -7.0, 2.5])
    e1, f1 = ref.total_energy_forces(case.x1, topo, fc.UNITISH, refs)
    e2, f2 = ref.total_energy_forces(case.x1 @ rot.T + shift, topo, fc.UNITISH, refs)
    for style in ref.STYLES:
        scale = max(np.linalg.norm(f1[style]), 1e-12)
        assert e2[style] == pytest.approx(e1[style], rel=1e-11, abs=1e-12)
        assert np.linalg.norm(f2[style] - f1[style] @ rot.T) / scale < 1e-10
        assert np.linalg.norm(f1[style].sum(axis=0)) / scale < 1e-12
        torque = np.cross(case.x1 - case.x1.mean(axis=0), f1[style]).sum(axis=0)
        assert np.linalg.norm(torque) / (scale * fc.D_P) < 1e-11


def test_atom_order_symmetry():
    """Reversed angles/dihedrals and permuted improper neighbours give the same result."""
    case = fc.hub(np.random.default_rng(5), k=6, tails=2)
    topo = case.topology()
    refs = ref.reference_values(case.x0, topo)
    e1, f1 = ref.total_energy_forces(case.x1, topo, fc.UNITISH, refs)
    flipped = dict(topo)
    flipped["angles"] = topo["angles"][:, ::-1].copy()
    flipped["dihedrals"] = topo["dihedrals"][:, ::-1].copy()
    perm = np.random.default_rng(1).permuted(topo["impropers"][:, 1:], axis=1)
    flipped["impropers"] = np.column_stack([topo["impropers"][:, 0], perm])
    refs2 = ref.reference_values(case.x0, flipped)
    e2, f2 = ref.total_energy_forces(case.x1, flipped, fc.UNITISH, refs2)
    assert len(topo["impropers"]) == 20 and len(topo["dihedrals"]) > 0
    for style in ref.STYLES:
        assert e2[style] == pytest.approx(e1[style], rel=1e-12)
        assert np.allclose(f2[style], f1[style], rtol=0, atol=1e-12 * np.abs(f1[style]).max())


def _chain(dev1_deg, dev2_deg, dihedral_deg):
    """Four atoms a-b-c-d with tee deviations from 180 deg and a dihedral angle (deg)."""
    t1, t2, p = np.radians([180.0 - dev1_deg, 180.0 - dev2_deg, dihedral_deg])
    b, c = np.zeros(3), np.array([fc.D_P, 0.0, 0.0])
    a = b + fc.D_P * np.array([np.cos(t1), np.sin(t1), 0.0])
    d = c + fc.D_P * np.array([-np.cos(t2), np.sin(t2) * np.cos(p), np.sin(t2) * np.sin(p)])
    return np.array([a, b, c, d])


def _atan2_cos_phi(x):
    b1, b2, b3 = x[1] - x[0], x[2] - x[1], x[3] - x[2]
    n1, n2 = np.cross(b1, b2), np.cross(b2, b3)
    phi = np.arctan2(np.linalg.norm(b2) * b1 @ n2, n1 @ n2)
    return np.cos(phi)


def test_dihedral_exact_formula_inside_band():
    """Where both tee angles are in [10, 170] deg the torsion is exactly 1/2 k (cos - cos0)^2."""
    rng = np.random.default_rng(2)
    q = np.array([[0, 1, 2, 3]])
    for _ in range(50):
        dev1, dev2 = rng.uniform(10.0, 170.0, 2)
        x = _chain(dev1, dev2, rng.uniform(-180, 180))
        c0 = rng.uniform(-1, 1)
        e, _ = ref.dihedral_energy_forces(x, q, 3.7, [c0])
        assert e == pytest.approx(0.5 * 3.7 * (_atan2_cos_phi(x) - c0) ** 2, rel=1e-12, abs=1e-15)


def test_dihedral_switch_band():
    """Below 5 deg from straight the torsion is off, between 5 and 10 it fades smoothly."""
    q = np.array([[0, 1, 2, 3]])
    devs = np.linspace(0.0, 14.0, 281)
    es = []
    for dev in devs:
        x = _chain(dev, 40.0, 70.0)
        e, f = ref.dihedral_energy_forces(x, q, 1.0, [np.cos(np.radians(150.0))])
        assert np.isfinite(e) and np.all(np.isfinite(f))
        es.append(e)
    es = np.array(es)
    full = 0.5 * (np.cos(np.radians(70.0)) - np.cos(np.radians(150.0))) ** 2
    assert np.all(es[devs < 4.999] == 0.0)
    assert np.allclose(es[devs >= 10.0], full, rtol=1e-12)
    band = (devs > 5.0) & (devs < 10.0)
    assert np.all((es[band] > 0.0) & (es[band] < full))
    assert np.all(np.diff(es[devs <= 10.0]) >= 0.0)         # monotone fade-in
    assert np.abs(np.diff(es)).max() < 0.05 * full            # no jump on a 0.05 deg grid


def test_switch_function():
    x = np.linspace(0.0, 0.1, 100001)
    s, ds = ref.switch(x)
    assert np.all(s[x <= ref.X_LO] == 0.0) and np.all(s[x >= ref.X_HI] == 1.0)
    assert np.all(np.diff(s) >= 0.0)
    h = x[1] - x[0]
    assert np.allclose(np.gradient(s, h)[1:-1], ds[1:-1], atol=2e-3 * ds.max())
    # C2 at both ends: the slope vanishes there
    assert ref.switch(ref.X_LO)[1] == 0.0 and ref.switch(ref.X_HI)[1] == 0.0
    assert ref.switch(0.5 * (ref.X_LO + ref.X_HI))[0] == pytest.approx(0.5)


def test_inversion_exact_formula():
    """cos xi against arcsin of the out-of-plane angle for a generic centre."""
    rng = np.random.default_rng(4)
    m = np.array([[0, 1, 2, 3]])
    for _ in range(30):
        x = np.vstack([np.zeros(3), rng.normal(size=(3, 3)) * fc.D_P])
        c0 = rng.uniform(0.0, 1.0, 3)
        e, _ = ref.improper_energy_forces(x, m, 2.0, c0)
        want = 0.0
        for t, (i, k, l) in enumerate(ref.IMPROPER_TERMS):
            u, w, r = x[i], x[k], x[l]
            sin_theta = np.linalg.norm(np.cross(u, w)) / (np.linalg.norm(u) * np.linalg.norm(w))
            n = np.cross(u, w) / np.linalg.norm(np.cross(u, w))
            xi = np.arcsin(abs(n @ r) / np.linalg.norm(r))
            want += ref.switch(sin_theta**2)[0] * (np.cos(xi) - c0[t]) ** 2
        assert e == pytest.approx(want, rel=1e-9, abs=1e-14)


def test_degenerate_limits_finite():
    """Exactly straight chains, exactly planar centres and a bond along the plane normal."""
    for case in fc.degenerate_cases():
        topo = case.topology()
        refs = ref.reference_values(case.x0, topo)
        e, f = ref.total_energy_forces(case.x1, topo, fc.UNITISH, refs)
        assert all(np.isfinite(v) for v in e.values())
        assert all(np.all(np.isfinite(v)) for v in f.values())
        if case.name == "straight":
            assert np.all(np.isnan(refs["dihedrals"]))
            assert e["dihedral"] == 0.0
        else:
            assert np.allclose(refs["impropers"], 1.0)
            assert e["improper"] == pytest.approx(0.0, abs=1e-20)
    # out-of-plane bond exactly along the normal: cos xi = 0, cusp, zero subgradient
    x = np.array([[0.0, 0, 0], [1.0, 0, 0], [0, 1.0, 0], [0, 0, 1.0]]) * fc.D_P
    e, f = ref.improper_energy_forces(x, [[0, 1, 2, 3]], 1.0, [0.5, 0.5, 0.5])
    assert np.isfinite(e) and np.all(np.isfinite(f))
    assert e == pytest.approx(3 * 0.5 * 0.25)


def test_unset_reference_contributes_nothing():
    case = fc.collinear_chain(np.random.default_rng(8), n=8, dev_deg=(1.0, 4.0))
    topo = case.topology()
    refs = ref.reference_values(case.x0, topo)
    assert np.all(np.isnan(refs["dihedrals"]))  # every chain tee is within 5 deg of straight
    bent = case.x0.copy()  # kink the chain at its third atom: tees 2-3-4 and 3-4-5 open up
    bent[2] += 0.3 * fc.D_P * fc._perpendicular(bent[3] - bent[2], np.random.default_rng(1))
    e, f = ref.dihedral_energy_forces(bent, topo["dihedrals"], 5.0, refs["dihedrals"])
    assert e == 0.0 and not f.any()
    captured = ref.capture_unset(bent, topo, refs)
    assert np.isfinite(captured["dihedrals"]).any()
    assert np.isnan(refs["dihedrals"]).all()  # input left untouched
    e, f = ref.dihedral_energy_forces(bent, topo["dihedrals"], 5.0, captured["dihedrals"])
    assert e == pytest.approx(0.0, abs=1e-20) and np.abs(f).max() < 1e-12


def test_damping_forces():
    rng = np.random.default_rng(9)
    v = rng.normal(size=(6, 3)) * 10.0
    wall = np.array([False, False, False, False, True, True])
    v[wall] = 0.0
    bonds = [(0, 1), (1, 2), (2, 3), (3, 4), (0, 5)]
    ub = [(0, 2), (1, 3)]
    f = ref.damping_forces(v, bonds, wall, f_pp=2.0, f_ps=3.0, ub_pairs=ub, f_ub=0.02)
    want = np.zeros_like(v)
    for i, j in [(0, 1), (1, 2), (2, 3)]:
        want[i] -= 2.0 * (v[i] - v[j])
        want[j] -= 2.0 * (v[j] - v[i])
    for i, k in ub:
        want[i] -= 0.02 * (v[i] - v[k])
        want[k] -= 0.02 * (v[k] - v[i])
    want[3] -= 3.0 * v[3]
    want[0] -= 3.0 * v[0]
    assert np.allclose(f, want, rtol=1e-14, atol=1e-12)
    assert not f[wall].any()
    # without wall bonds momentum is conserved; damping always dissipates
    f2 = ref.damping_forces(v, bonds[:3], wall, 2.0, 3.0, ub, 0.02)
    assert np.allclose(f2.sum(axis=0), 0.0, atol=1e-12)
    assert (f * v).sum() < 0.0 and (f2 * v).sum() < 0.0
    # rigid translation of the aggregate: no internal damping
    vt = np.tile([1.0, 2.0, 3.0], (6, 1))
    assert np.allclose(ref.damping_forces(vt, bonds[:3], wall, 2.0, 3.0, ub, 0.02), 0.0)


def test_virial_of_pair_force():
    x = np.array([[0.0, 0.0, 0.0], [3.0, 4.0, 0.0]])
    e, f = ref.bond_energy_forces(x, [[0, 1]], 2.0, 4.0)
    assert e == pytest.approx(1.0)
    assert np.allclose(f[1], [-1.2, -1.6, 0.0]) and np.allclose(f[0], -f[1])
    w = ref.virial(x, f)
    assert np.allclose(w, [3 * -1.2, 4 * -1.6, 0.0, 3 * -1.6, 0.0, 0.0])
