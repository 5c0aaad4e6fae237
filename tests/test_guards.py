"""Physics guards of fix fam/topology: a run that has lost its meaning stops with a FAM error
that names the cause, in plain LAMMPS scripts with the FAM styles and in the impact deck;
normal impacts at several speeds never trigger them.

* non-finite positions or velocities of a moving atom (a NaN velocity used to run on and form
  bonds: distance tests with NaN are false);
* overlapping unbonded spheres at set-up (the fix would bond them with a compressed spring);
* a bond about to form deep inside the contact distance (the atoms moved through each other
  within one step);
* a step above velocity Verlet's limit for the current bonds, omega_b dt > 2 with omega_b the
  Gershgorin bound that fix fam/timestep uses (``src/USER-FAM/fam_step_bound.h``), at set-up
  and after bond events.

All lengths nm, times ns (LAMMPS ``units nano``).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

import topology_util as tu
from conftest import ROOT, needs_plugin, run_lmp

pytestmark = needs_plugin

DECK = ROOT / "inputs" / "impact.in"


def script(tmp_path, x, bonds, v=None, dt=1e-4, topo_args="", nsteps=10, extra=""):
    """A plain LAMMPS input (tests/topology_util.deck) for spheres x with bonds, then the
    commands extra, run nsteps."""
    f = tmp_path / "s.data"
    tu.make_data(f, x, bonds, np.ones(len(x), int), velocities=v, with_configs=True)
    text = tu.deck(f, dt=dt, topo_args=topo_args) + extra + f"thermo 1\nrun {nsteps}\n"
    path = tmp_path / "in.lmp"
    path.write_text(text)
    return path


def fails_with(path, message, nprocs=1):
    proc = run_lmp(path, nprocs=nprocs, cwd=path.parent, timeout=300, check=False)
    out = proc.stdout + proc.stderr
    assert proc.returncode != 0, out[-3000:]
    assert message in out, out[-3000:]
    assert "Traceback" not in out
    return out


def chain(n):
    """n touching spheres along x (bonded), well apart from everything else."""
    return np.array([[k * tu.D_P, 0.0, 0.0] for k in range(n)]), [(k, k + 1) for k in
                                                                   range(1, n)]


# --------------------------------------------------------------------------- non-finite state
@pytest.mark.parametrize("nprocs", [1, 2])
def test_nan_velocity_stops_the_run(tmp_path, nprocs):
    """A NaN velocity set by a LAMMPS command (inf - inf): stopped on the first step."""
    x, bonds = tu.random_aggregate(12, seed=4)
    nan = "variable bad atom (1e308*10)-(1e308*10)\nset atom 6 vy v_bad\n"
    out = fails_with(script(tmp_path, x, bonds, extra=nan), "non-finite position or velocity",
                     nprocs=nprocs)
    assert "atom 6 " in out


def test_infinite_velocity_stops_the_run(tmp_path):
    x, bonds = tu.random_aggregate(8, seed=5)
    inf = "variable big atom 1e308*10\nset atom 3 vx v_big\n"
    fails_with(script(tmp_path, x, bonds, extra=inf, nsteps=5),
               "non-finite position or velocity")


# --------------------------------------------------------------------------- overlaps
def test_overlapping_unbonded_spheres_are_refused_at_setup(tmp_path):
    """Two unbonded spheres 6 nm apart (d_p = 20 nm): an error before the first step."""
    x = np.array([[0.0, 0.0, 0.0], [6.0, 0.0, 0.0]])
    out = fails_with(script(tmp_path, x, []), "overlapping unbonded spheres")
    assert "atoms 1 and 2 are 6 apart" in out


def test_overlap_in_the_impact_deck(tmp_path):
    """The same aggregate through inputs/impact.in: the deck stops, no result is written."""
    x = np.array([[0.0, 0.0, 0.0], [6.0, 0.0, 0.0], [0.0, tu.D_P, 0.0]])
    agg = tmp_path / "agg.data"
    tu.make_data(agg, x, [(1, 3)], np.ones(3, int), with_configs=True)
    out_dir = tmp_path / "out"
    proc = run_lmp(DECK, variables={"fam_root": ROOT, "agg": agg, "U": 10, "out": out_dir},
                   cwd=tmp_path, timeout=300, check=False)
    text = proc.stdout + proc.stderr
    assert proc.returncode != 0 and "overlapping unbonded spheres" in text, text[-3000:]
    assert not (out_dir / "summary.json").exists()


def test_touching_unbonded_spheres_at_r0_are_accepted(tmp_path):
    """At r0 to rounding the pair is a contact, not an overlap: it bonds on the first step."""
    x = np.array([[0.0, 0.0, 0.0], [tu.D_P * (1 - 1e-9), 0.0, 0.0]])
    path = script(tmp_path, x, [], nsteps=2)
    proc = run_lmp(path, cwd=tmp_path, timeout=300)
    assert "ERROR" not in proc.stdout


def test_contact_deep_inside_r0_names_the_step(tmp_path):
    """Two unbonded spheres 0.5 nm beyond contact closing at 1000 m/s with a 2 ps step: the
    first step takes them 1.5 nm inside r0 (7.5 %): the atoms moved through each other."""
    x = np.array([[0.0, 0.0, 0.0], [tu.D_P + 0.5, 0.0, 0.0]])
    v = np.array([[500.0, 0.0, 0.0], [-500.0, 0.0, 0.0]])
    out = fails_with(script(tmp_path, x, [], v=v, dt=2e-3, nsteps=3),
                     "moved through each other within one step")
    assert "reduce the time step" in out


# --------------------------------------------------------------------------- unstable step
def dimer_omega():
    """Gershgorin bound of a free dimer: 2 k_s / m."""
    return np.sqrt(2 * tu.K_S / tu.MASS)


@pytest.mark.parametrize("nprocs", [1, 2])
def test_unstable_step_is_refused_at_setup(tmp_path, nprocs):
    x, bonds = chain(2)
    dt = 2.5 / dimer_omega()
    out = fails_with(script(tmp_path, x, bonds, dt=dt), "unstable time step for the current "
                     "bonds at set-up", nprocs=nprocs)
    assert "omega_b dt = 2.5 " in out


def test_stable_step_just_below_the_limit_runs(tmp_path):
    x, bonds = chain(2)
    proc = run_lmp(script(tmp_path, x, bonds, dt=1.9 / dimer_omega()), cwd=tmp_path,
                   timeout=300)
    assert "ERROR" not in proc.stdout


def test_unstable_step_after_a_bond_forms(tmp_path):
    """No bond at set-up (nothing limits the step); the contact that forms on the first step
    makes the step unstable: stopped after the events of that step."""
    x = np.array([[0.0, 0.0, 0.0], [tu.D_P + 0.02, 0.0, 0.0]])
    v = np.array([[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]])
    dt = 3.0 / dimer_omega()
    fails_with(script(tmp_path, x, [], v=v, dt=dt, nsteps=5),
               "unstable time step for the current bonds after the bond events of step 1")


@pytest.mark.parametrize("nprocs,newton", [(1, "on"), (2, "on"), (2, "off")])
def test_unstable_step_after_two_dimers_join(tmp_path, nprocs, newton):
    """Two dimers, each stable (omega_b dt = 1.6), meet end to end: the joined inner spheres
    carry two bonds (omega_b dt >= 1.6 sqrt 2 > 2).  The check after the events sums the rows
    of the atoms the events touched only; with 2 ranks the new bond joins atoms of both
    (the box is split at x = 0), so the rows need the ghosts' sums."""
    a = tu.D_P / 2 + 0.01
    x = np.array([[-a - tu.D_P, 0, 0], [-a, 0, 0], [a, 0, 0], [a + tu.D_P, 0, 0]])
    v = np.array([[1.0, 0, 0], [1.0, 0, 0], [-1.0, 0, 0], [-1.0, 0, 0]])
    f = tmp_path / "s.data"
    tu.make_data(f, x, [(1, 2), (3, 4)], np.ones(4, int), velocities=v, with_configs=True)
    path = tmp_path / "in.lmp"
    path.write_text(tu.deck(f, newton_bond=newton, dt=1.6 / dimer_omega())
                    + "thermo 1\nrun 5\n")
    fails_with(path, "unstable time step for the current bonds after the bond events of step",
               nprocs=nprocs)


def test_too_long_step_in_the_deck_is_named_not_a_capacity_overflow(tmp_path):
    """-var dt 0.01 (26x the case's stable step) stops with the step error instead of running
    to a 'settled' result or an angle-capacity overflow."""
    out_dir = tmp_path / "out"
    proc = run_lmp(DECK, variables={"fam_root": ROOT, "U": 10, "dt": 0.01, "out": out_dir},
                   cwd=tmp_path, timeout=300, check=False)
    text = proc.stdout + proc.stderr
    assert proc.returncode != 0, text[-3000:]
    assert "unstable time step for the current bonds" in text, text[-3000:]
    assert "angles per atom" not in text
    assert not (out_dir / "summary.json").exists()


# --------------------------------------------------------------------------- no false alarms
@pytest.mark.parametrize("case, U", [(10, 0.5), (10, 5), (10, 50), (10, 200), (1, 20),
                                     (1, 200)])
def test_normal_impacts_do_not_trigger(tmp_path, case, U):
    out_dir = tmp_path / "out"
    proc = run_lmp(DECK, variables={"fam_root": ROOT, "case": case, "U": U, "out": out_dir,
                                    "write_files": 0},
                   cwd=tmp_path, timeout=600, check=False)
    assert proc.returncode == 0, (proc.stdout + proc.stderr)[-3000:]
    summary = json.loads((out_dir / "summary.json").read_text())
    assert summary["U"] == pytest.approx(U)
