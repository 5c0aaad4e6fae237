"""fix fam/timestep: the step from the Gershgorin bound of the actual bond network.

* the bound the fix reports equals an independent numpy evaluation of the same block
  Gershgorin formula (bonds, Urey-Bradley pairs, immobile wall partners), with newton_bond
  on and off, and it is an upper bound of the true highest angular frequency: the largest
  eigenvalue of the mass-weighted Hessian of the full FAM energy, by central differences of
  LAMMPS's own forces;
* dt = omega_dt / bound, capped by ``max``; the step follows bond events at once (a bond
  forms: the bound rises, the step drops) and LAMMPS's time advances by the step in force;
* 1, 2 and 3 ranks, newton_bond on and off: the same steps and the same events;
* bad input gives clear errors.
"""

from __future__ import annotations

import numpy as np
import pytest

import forcecase as fc
import topology_util as tu
from conftest import run_lmp
from fam import topology as famtopo

OMEGA_DT = 0.3


def gershgorin(x, types, bonds, k_ub, moving):
    """Independent evaluation of fix fam/timestep's bound (1/ns) from positions and bonds."""
    mass = np.where(np.asarray(types) == 2, tu.MASS_WALL, tu.MASS)
    row = np.zeros(len(x))

    def spring(i, j, k):
        off = k / np.sqrt(mass[i] * mass[j]) if moving[i] and moving[j] else 0.0
        if moving[i]:
            row[i] += k / mass[i] + off
        if moving[j]:
            row[j] += k / mass[j] + off

    for a, b in bonds:
        i, j = a - 1, b - 1
        wall = types[i] == 2 or types[j] == 2
        k, r0 = (tu.K_PS, tu.R0_WALL) if wall else (tu.K_S, tu.D_P)
        r = np.linalg.norm(x[i] - x[j])
        spring(i, j, k * max(1.0, abs(1.0 - r0 / r)))
    for a, b in famtopo.urey_bradley_pairs(famtopo.adjacency(bonds)):
        spring(a - 1, b - 1, k_ub)
    return float(np.sqrt(row[moving].max()))


def aggregate_on_wall(seed=8):
    """12 touching particles, three wall spheres bonded to the lowest one, bonds stretched
    and compressed by up to 0.02 nm (the Hessian is not that of the contact geometry)."""
    rng = np.random.default_rng(seed)
    xa, bonds = tu.random_aggregate(12, seed=seed)
    low = int(np.argmin(xa[:, 2]))
    dirs = [np.array([np.sin(a), 0.3 * np.cos(a), -1.0]) for a in (0.0, 2.1, 4.2)]
    wall = np.array([xa[low] + tu.R0_WALL * d / np.linalg.norm(d) for d in dirs])
    n = len(xa)
    xa = xa + rng.uniform(-0.01, 0.01, size=xa.shape)
    x = np.vstack([xa, wall])
    bonds = sorted(bonds + [(low + 1, n + k + 1) for k in range(3)])
    types = np.array([1] * n + [2] * 3)
    return x, bonds, types


def true_omega(lmp, moving, h=1e-4):
    """sqrt of the largest eigenvalue of M^-1/2 H M^-1/2 over the moving atoms, H by central
    differences of LAMMPS's forces (all FAM terms, not only the springs of the bound)."""
    x = fc.gather(lmp, "x")
    idx = np.where(moving)[0]
    H = np.zeros((3 * len(idx), 3 * len(idx)))
    for a, i in enumerate(idx):
        for d in range(3):
            f_pm = []
            for step in (h, -h):
                xs = x.copy()
                xs[i, d] += step
                fc.scatter_positions(lmp, xs)
                lmp.command("run 0 post no")
                f_pm.append(fc.gather(lmp, "f")[idx].ravel())
            H[:, 3 * a + d] = -(f_pm[0] - f_pm[1]) / (2 * h)
    fc.scatter_positions(lmp, x)
    H = 0.5 * (H + H.T)
    w = 1.0 / np.sqrt(np.repeat(np.full(len(idx), tu.MASS), 3))
    lam = np.linalg.eigvalsh(w[:, None] * H * w[None, :])
    return float(np.sqrt(lam.max()))


@pytest.mark.parametrize("newton", ["on", "off"])
def test_bound_is_the_gershgorin_bound_and_covers_the_true_frequency(new_lammps, tmp_path,
                                                                       newton):
    x, bonds, types = aggregate_on_wall()
    f = tmp_path / "d.data"
    tu.make_data(f, x, bonds, types, with_configs=True)
    lmp = new_lammps()
    lmp.commands_string(tu.deck(f, newton_bond=newton, topo_args=None, integrate=False))
    lmp.command(f"fix ts agg fam/timestep {OMEGA_DT}")
    lmp.command("run 0 post no")
    omega = lmp.extract_fix("ts", 0, 1, 1)
    moving = types == 1
    ref = gershgorin(fc.gather(lmp, "x"), types, bonds, tu.COEFFS["k_ub"], moving)
    assert omega == pytest.approx(ref, rel=1e-12)
    assert lmp.extract_global("dt") == pytest.approx(OMEGA_DT / ref, rel=1e-14)
    assert lmp.extract_fix("ts", 0, 1, 0) == lmp.extract_global("dt")
    # the bound covers the highest mode and is not absurdly loose (a 12-particle aggregate)
    w_true = true_omega(lmp, moving)
    assert w_true <= omega * (1 + 1e-6)
    assert omega < 3.0 * w_true
    # the worst-case bound of the deck (12 + 6 bonds per particle) is far above it
    worst = np.sqrt((24 * tu.K_S + 6 * tu.K_PS) / tu.MASS)
    assert omega < 0.8 * worst


def test_max_caps_the_step(new_lammps, tmp_path):
    x, bonds, types = aggregate_on_wall()
    f = tmp_path / "d.data"
    tu.make_data(f, x, bonds, types, with_configs=True)
    lmp = new_lammps()
    lmp.commands_string(tu.deck(f, topo_args=None, integrate=False))
    lmp.command(f"fix ts agg fam/timestep {OMEGA_DT} max 1e-5")
    lmp.command("run 0 post no")
    assert lmp.extract_global("dt") == 1e-5
    assert OMEGA_DT / lmp.extract_fix("ts", 0, 1, 1) > 1e-5


def collision_data(tmp_path):
    """A dimer and a monomer approaching along x (a bond forms), no wall."""
    x = np.array([[0.0, 0.0, 0.0], [tu.D_P, 0.0, 0.0], [2 * tu.D_P + 0.3, 0.0, 0.0]])
    v = np.zeros_like(x)
    v[2, 0] = -3.0
    f = tmp_path / "c.data"
    tu.make_data(f, x, [(1, 2)], np.ones(3, int), velocities=v, with_configs=True, pad=20.0)
    return f


def test_step_follows_bond_events_and_time_advances_by_it(new_lammps, tmp_path):
    f = collision_data(tmp_path)
    lmp = new_lammps()
    lmp.commands_string(tu.deck(f, damping="13.37 0.1337 30.0"))
    lmp.command(f"fix ts agg fam/timestep {OMEGA_DT}")
    lmp.command("run 0")
    dt0 = lmp.extract_global("dt")
    # dimer: both rows k/m + k/m
    assert dt0 == pytest.approx(OMEGA_DT / np.sqrt(2 * tu.K_S / tu.MASS), rel=1e-12)
    t, steps = lmp.get_thermo("time"), []
    for _ in range(400):
        lmp.command("run 1 pre no post no")
        t_new = lmp.get_thermo("time")
        steps.append((lmp.extract_fix("topo", 0, 1, 1), lmp.extract_global("dt"), t_new - t))
        t = t_new
    formed = [s for s in steps if s[0] > 0]
    assert formed, "no bond formed: the monomer did not reach the dimer"
    # every step advanced the time by the step size used in it (the step set at the end of
    # the previous step)
    used = [dt0] + [s[1] for s in steps[:-1]]
    assert np.allclose([s[2] for s in steps], used, rtol=1e-9, atol=0)
    # after the formation: a chain of 3 (middle row 2k/m + 2k/m) and a Urey-Bradley pair
    k_ub = tu.COEFFS["k_ub"]
    mid = np.sqrt((4 * tu.K_S) / tu.MASS)
    end = np.sqrt((2 * tu.K_S + 2 * k_ub) / tu.MASS)
    first = next(i for i, s in enumerate(steps) if s[0] > 0)
    assert steps[first][1] == pytest.approx(OMEGA_DT / max(mid, end), rel=1e-3)
    assert lmp.extract_fix("ts", 0, 1, 4) >= 1
    assert lmp.extract_fix("ts", 0, 1, 2) == pytest.approx(steps[first][1])
    assert lmp.extract_fix("ts", 0, 1, 3) == pytest.approx(dt0)


def _mpi_deck(tmp_path, data, newton, tag):
    out = tmp_path / f"steps_{tag}.txt"
    text = tu.deck(data, newton_bond=newton, boundary="s s s", dt=5e-4,
                   damping="13.37 0.1337 30.0", topo_args="neighcheck agg")
    text = tu.without_pair_style(text)
    text += "\n".join([
        f"fix ts agg fam/timestep {OMEGA_DT}",
        f'fix pr all print 1 "$(step) $(dt:%.17g) $(time:%.17g) $(f_topo[2])" file {out} '
        "screen no",
        "thermo 500",
        "run 600",
    ]) + "\n"
    deck = tmp_path / f"in.{tag}"
    deck.write_text(text)
    return deck, out


def test_ranks_and_newton_give_the_same_steps(tmp_path):
    import test_topology_mpi as tmpi

    data = tmpi.two_aggregates(tmp_path)
    got = {}
    for newton in ("on", "off"):
        for nprocs in (1, 2, 3):
            tag = f"{newton}{nprocs}"
            deck, out = _mpi_deck(tmp_path, data, newton, tag)
            run_lmp(deck, nprocs=nprocs, cwd=tmp_path, timeout=300)
            got[tag] = np.loadtxt(out, comments="#")
    ref = got["on1"]
    assert ref[-1, 3] > 0, "no bonds formed: the aggregates did not collide"
    assert len(np.unique(ref[:, 1])) > 1, "the step never changed"
    for tag, a in got.items():
        assert a.shape == ref.shape, tag
        assert np.array_equal(a[:, 3], ref[:, 3]), tag
        assert np.allclose(a[:, 1], ref[:, 1], rtol=1e-12, atol=0), tag


@pytest.mark.parametrize("fixcmd, message", [
    ("fix ts agg fam/timestep 0", "must be in (0, 2)"),
    ("fix ts agg fam/timestep 2.5", "must be in (0, 2)"),
    ("fix ts agg fam/timestep 0.3 bogus 1", "unknown keyword bogus"),
    ("fix ts agg fam/timestep 0.3 max -1", "max -1"),
    ("fix ts agg fam/timestep 0.3 every -2", "every -2"),
    ("fix ts agg fam/timestep", "fix fam/timestep"),
])
def test_bad_input_gives_clear_error(new_lammps, tmp_path, fixcmd, message):
    f = collision_data(tmp_path)
    lmp = new_lammps()
    lmp.commands_string(tu.deck(f))
    with pytest.raises(Exception) as err:
        lmp.commands_string(fixcmd + "\nrun 1\n")
    assert message in str(err.value)


def test_requires_bond_style_fam(new_lammps, tmp_path):
    f = collision_data(tmp_path)
    lmp = new_lammps()
    lmp.commands_string(tu.with_harmonic_bonds(tu.deck(f, topo_args=None)))
    with pytest.raises(Exception) as err:
        lmp.commands_string("fix ts agg fam/timestep 0.3\nrun 1\n")
    assert "requires bond_style fam" in str(err.value)
