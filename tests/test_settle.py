"""fix fam/settle, the end criterion of an impact, on systems whose answer is known without
the C++:

* a damped dimer (two bonded spheres, relative velocity along the bond): the energy of the
  relative motion is that of a damped linear oscillator, so the dissipation in every window
  is known analytically; the fix must stop at the end of the first window whose dissipation
  is below the threshold (the prediction is made here, from the analytic solution);
* a run that never settles stops at tmax with the settled flag unset;
* a bond break restarts the window (the run ends one window after the first check that saw
  the break, not one window after the start);
* an atom in the ``wall`` region stops with an error naming it; a non-finite velocity stops
  the settle run through fix fam/topology's guard;
* bad arguments give errors naming the keyword;
* 1 and 2 MPI ranks stop on the same step;
* ``separated yes``: free singlets that can no longer meet end the run at the first check,
  singlets whose straight lines pass within contact distance, one heading for the wall, or
  a dimer whose internal energy could still break its bond do not; the damped dimer ends at
  the check the analytic decay predicts; a shattered impact ends earlier with the same bond
  events and fragments, on 1 and 2 ranks.
"""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest

import topology_util as tu
from conftest import ROOT, run_lmp

F_PP = 13.37            # pN ns/nm (ag/ns), the 20 nm damping of tests/test_damping.py
DT = 1e-4               # ns
CHECK = 0.1             # ns: 1000 steps
WINDOW = 0.5            # ns: 5 checks
SPEED = 1.0             # nm/ns: the "impact speed" of the thresholds
V0 = 0.5                # initial speed of each sphere along the bond (nm/ns)


def dimer_energy(t):
    """Energy of the relative motion of the dimer (centre of mass at rest) at times ``t``.

    Relative coordinate u = r - r0: m u'' = -2 k u - 2 f u' (fix fam/damping acts on the
    relative velocity of the bond), u(0) = 0, u'(0) = 2 V0; E = m u'^2 / 4 + k u^2 / 2.
    """
    m, k, f = tu.MASS, tu.K_S, F_PP
    gamma = f / m
    wd = math.sqrt(2 * k / m - gamma ** 2)
    t = np.asarray(t, float)
    a = 2 * V0 / wd
    u = a * np.exp(-gamma * t) * np.sin(wd * t)
    du = a * np.exp(-gamma * t) * (wd * np.cos(wd * t) - gamma * np.sin(wd * t))
    return m * du ** 2 / 4 + k * u ** 2 / 2


def predicted_settle(etol: float) -> tuple[int, float]:
    """(window index, dissipation) of the first window [k-1, k] W whose analytic dissipation
    is at most etol * 1/2 M SPEED^2 (windows start at t = 0 and follow each other)."""
    threshold = etol * 0.5 * 2 * tu.MASS * SPEED ** 2
    for k in range(1, 1000):
        d = window_dissipation(k)
        if d <= threshold:
            return k, d
    raise AssertionError("no window below the threshold")


def dimer_commands(path, v0=V0, settle="", dt=DT) -> str:
    x = np.array([[0.0, 0.0, 0.0], [tu.D_P, 0.0, 0.0]])
    v = np.array([[-v0, 0.0, 0.0], [v0, 0.0, 0.0]])
    tu.make_data(path, x, [(1, 2)], [1, 1], velocities=v)
    return (tu.deck(path, damping=f"{F_PP} 0.0 0.0", dt=dt)
            + f"fix settle agg fam/settle topo damp speed {SPEED} check {CHECK} "
              f"window {WINDOW} {settle}\n")


def settle_vector(lmp) -> list[float]:
    return [lmp.extract_fix("settle", 0, 1, i) for i in range(14)]


def window_dissipation(j: int) -> float:
    """Analytic dissipation in window j, i.e. in [(j - 1) W, j W]."""
    return float(dimer_energy((j - 1) * WINDOW) - dimer_energy(j * WINDOW))


def etol_between_windows(k: int) -> float:
    """An etol whose threshold lies halfway (geometrically) between the analytic
    dissipations of windows k - 1 and k: window k is the first below it, robustly."""
    return (math.sqrt(window_dissipation(k - 1) * window_dissipation(k))
            / (0.5 * 2 * tu.MASS * SPEED ** 2))


@pytest.mark.parametrize("k", [3, 6])
def test_damped_dimer_settles_when_the_analytic_decay_says(new_lammps, tmp_path, k):
    etol = etol_between_windows(k)
    k_pred, d_pred = predicted_settle(etol)
    assert k_pred == k
    lmp = new_lammps()
    lmp.commands_string(dimer_commands(tmp_path / "dimer.data",
                                       settle=f"vrest 1e-3 etol {etol:.12g} tmax 100"))
    lmp.command("run 1000000")
    v = settle_vector(lmp)
    t_pred = k_pred * WINDOW
    print(f"settled at t = {v[2]:.6f} ns, predicted {t_pred:.6f} ns "
          f"(window dissipation {v[6]:.4g}, analytic {d_pred:.4g})")
    assert v[0] == 1 and v[1] == 1                      # settled flag, reason
    assert abs(v[2] - t_pred) <= CHECK + 1e-9           # within one check interval
    assert lmp.get_thermo("step") == pytest.approx(t_pred / DT, abs=CHECK / DT)
    assert v[6] == pytest.approx(d_pred, rel=0.02)      # the window's dissipation
    assert v[7] == 0.0                                  # nothing approaches in -z
    assert v[4] == 0.0                                  # no topology change
    assert v[10] == pytest.approx(etol * tu.MASS * SPEED ** 2, rel=1e-12)
    assert v[12] == pytest.approx(t_pred / CHECK, abs=1)


def test_a_run_that_never_settles_stops_at_tmax_unsettled(new_lammps, tmp_path):
    lmp = new_lammps()
    lmp.commands_string(dimer_commands(tmp_path / "dimer.data",
                                       settle="vrest 1e-3 etol 1e-300 tmax 0.75"))
    lmp.command("run 1000000")
    v = settle_vector(lmp)
    assert v[0] == 0 and v[1] == 2
    assert 0.75 <= v[2] <= 0.75 + CHECK + 1e-9
    assert lmp.get_thermo("step") <= (0.75 + CHECK) / DT + 1
    # the timeout is released: a later run is not cut short
    lmp.command("run 50")
    assert lmp.get_thermo("step") == pytest.approx(v[2] / DT + 50, abs=1)


def test_contact_and_tmin_shift_the_earliest_end(new_lammps, tmp_path):
    """tmin counts from 'contact': with contact 0.3 and tmin 1.0 the dimer (settled after
    window 3 without them) ends at the first window end at or after t = 1.3."""
    etol = etol_between_windows(3)
    lmp = new_lammps()
    lmp.commands_string(dimer_commands(
        tmp_path / "dimer.data", settle=f"vrest 1e-3 etol {etol:.12g} tmin 1.0 contact 0.3 tmax 9"))
    lmp.command("run 1000000")
    v = settle_vector(lmp)
    assert v[1] == 1
    assert v[2] == pytest.approx(1.5, abs=1e-9)         # window ends: 0.5, 1.0, 1.5
    assert v[3] == pytest.approx(1.2, abs=1e-9)         # time after contact


def test_a_topology_change_restarts_the_window(new_lammps, tmp_path):
    """A dimer fast enough to break its bond in the first quarter period: the spheres then
    fly apart without dissipation, so every test passes from then on, but the window
    restarts at the first check after the break: the run ends at CHECK + WINDOW, not at
    WINDOW."""
    lmp = new_lammps()
    lmp.commands_string(dimer_commands(tmp_path / "dimer.data", v0=20.0,
                                       settle="vrest 1e6 etol 1e6 tmax 9"))
    lmp.command("run 1000000")
    v = settle_vector(lmp)
    assert lmp.extract_fix("topo", 0, 1, 0) == 1.0      # the bond broke
    assert 0 < v[4] < CHECK                              # exact time of the break
    assert v[1] == 1
    assert v[2] == pytest.approx(CHECK + WINDOW, abs=1e-9)


def test_an_atom_in_the_wall_region_stops_with_the_cause(new_lammps, tmp_path):
    lmp = new_lammps()
    text = dimer_commands(tmp_path / "dimer.data", settle="vrest 1 etol 1 tmax 9 wall -5 inner")
    text = text.replace("fix settle", "region inner block -100 100 -100 100 INF INF units box\n"
                                      "velocity agg set 0 0 -100 units box\nfix settle")
    lmp.commands_string(text)
    with pytest.raises(Exception, match=r"atom 1 went below the wall plane z = -5 inside the "
                                        r"wall region inner at step 50[01]: it passed through"):
        lmp.command("run 100000")


def test_going_around_the_wall_edge_is_not_an_error(new_lammps, tmp_path):
    """An atom that first goes below the wall plane outside the wall region (around the
    wall's edge) may then move under the wall: no error."""
    lmp = new_lammps()
    text = dimer_commands(tmp_path / "dimer.data", settle="vrest 1 etol 1 tmax 0.3 wall -5 inner")
    text = text.replace("fix settle", "region inner block 50 100 -100 100 INF INF units box\n"
                                      "velocity agg set 200 0 -100 units box\nfix settle")
    lmp.commands_string(text)
    lmp.command("run 100000")        # crosses z = -5 at x = 10, 30, then moves to x > 50 below it
    assert settle_vector(lmp)[1] == 2
    assert lmp.numpy.extract_atom("x")[:2, 0].min() > 50


def test_a_non_finite_velocity_stops_with_the_cause(new_lammps, tmp_path):
    lmp = new_lammps()
    lmp.commands_string(dimer_commands(tmp_path / "dimer.data",
                                       settle="vrest 1 etol 1 tmax 9"))
    lmp.command("run 10")
    v = lmp.numpy.extract_atom("v")
    ids = lmp.numpy.extract_atom("id")
    v[int(np.flatnonzero(ids == 2)[0]), 1] = float("nan")
    with pytest.raises(Exception, match=r"fam/topology: atom [12] has a non-finite position or "
                                        r"velocity on step 11"):
        lmp.command("run 100000")


@pytest.mark.parametrize("args,message", [
    ("", "keyword speed is required"),
    ("speed 1 check 0.1 window 0.5 vrest 1 etol 1", "keyword tmax is required"),
    ("speed 0 check 0.1 window 0.5 vrest 1 etol 1 tmax 1", "speed 0: must be > 0"),
    ("speed 1 check 0.1 window -1 vrest 1 etol 1 tmax 1", "window -1: must be > 0"),
    ("speed 1 check 0.1 window 0.5 vrest 0 etol 1 tmax 1", "vrest 0: must be > 0"),
    ("speed 1 check 0.1 window 0.5 vrest 1 etol 1 tmax 1 ufloor -2", "ufloor -2: must be >= 0"),
    ("speed 1 check 0.1 window 0.5 vrest 1 etol 1 tmax 1 tmin 2", "tmin 2 must be below tmax"),
    ("speed 1 check 0.1 window 0.5 vrest 1 etol 1 tmax 1 colour red", "unknown keyword colour"),
    ("speed 1 check 0.1 window 0.5 vrest 1 etol 1 tmax", "fix fam/settle tmax"),
])
def test_bad_arguments_are_named(new_lammps, tmp_path, args, message):
    lmp = new_lammps()
    lmp.commands_string(tu.deck(_file(tmp_path), damping=f"{F_PP} 0.0 0.0"))
    with pytest.raises(Exception, match=re.escape(message)):
        lmp.command(f"fix settle agg fam/settle topo damp {args}")


@pytest.mark.parametrize("ids,extra,message", [
    ("nope damp", "", "no fix with ID nope"),
    ("topo nve", "", "fix nve is nve, not fam/damping"),
    ("damp damp", "", "fix damp is fam/damping, not fam/topology"),
    ("topo damp", "approach over", "approach: region over does not exist"),
    ("topo damp", "wall 0 under", "wall: region under does not exist"),
])
def test_wrong_fixes_and_regions_are_named(new_lammps, tmp_path, ids, extra, message):
    lmp = new_lammps()
    lmp.commands_string(tu.deck(_file(tmp_path), damping=f"{F_PP} 0.0 0.0"))
    lmp.command(f"fix settle agg fam/settle {ids} speed 1 check 0.1 window 0.5 vrest 1 etol 1 "
                f"tmax 1 {extra}")
    with pytest.raises(Exception, match=re.escape(message)):
        lmp.command("run 10")


def _file(tmp_path):
    f = tmp_path / "dimer.data"
    dimer_commands(f)
    return f


@pytest.mark.parametrize("newton", ["on", "off"])
def test_one_and_two_ranks_stop_on_the_same_step(tmp_path, newton):
    etol = etol_between_windows(3)
    steps = []
    for n in (1, 2):
        deck = tmp_path / f"dimer_{n}.in"
        text = dimer_commands(tmp_path / "dimer.data",
                              settle=f"vrest 1e-3 etol {etol:.12g} tmax 100")
        text = text.replace("newton on on", f"newton on {newton}")
        deck.write_text(text + "run 1000000\n")
        proc = run_lmp(deck, nprocs=n, cwd=tmp_path, timeout=300)
        m = re.search(r"Fix fam/settle settle: settled at step (\d+)", proc.stdout)
        assert m, proc.stdout[-2000:]
        steps.append(int(m.group(1)))
    assert steps[0] == steps[1] == round(3 * WINDOW / DT)


# --------------------------------------------------------------------------- separated yes
SEP = "vrest 1e-3 etol 1e-300 tmax 5 separated yes"    # never settles by the window test
R0_MAX = max(tu.D_P, tu.R0_WALL)                         # the largest contact distance
PROVEN, DIMER_ENERGY, MAY_MEET, MAY_REACH_WALL = 0, 3, 4, 5


def spheres_commands(path, x, v, types=None, bonds=(), settle=SEP, boundary="f f f"):
    x, v = np.asarray(x, float), np.asarray(v, float)
    types = [1] * len(x) if types is None else types
    tu.make_data(path, x, list(bonds), types, velocities=v)
    return (tu.deck(path, damping=f"{F_PP} 0.0 0.0", boundary=boundary)
            + f"fix settle agg fam/settle topo damp speed {SPEED} check {CHECK} window "
              f"{WINDOW} {settle}\n")


def run_checks(lmp, n):
    """Run n check intervals (or until the fix stops the run); the fix's vector."""
    lmp.command(f"run {round(n * CHECK / DT)}")
    return settle_vector(lmp)


@pytest.mark.parametrize("b_over_reach,proven", [(1.05, True), (0.95, False)])
def test_separated_singlets_by_their_closest_approach(new_lammps, tmp_path, b_over_reach,
                                                      proven):
    """Two singlets fly toward each other on parallel lines b apart: they can never touch if
    b exceeds the largest contact distance (the run ends at the first check, reason 3,
    settled 1), and may if it does not (no end, the test names the pair)."""
    b = b_over_reach * R0_MAX
    x = [[0.0, 0.0, 0.0], [10 * tu.D_P, b, 0.0]]
    v = [[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]]
    lmp = new_lammps()
    lmp.commands_string(spheres_commands(tmp_path / "s.data", x, v))
    out = run_checks(lmp, 1.5)
    if proven:
        assert out[1] == 3 and out[0] == 1 and out[13] == PROVEN
        assert out[2] == pytest.approx(CHECK, abs=DT)
    else:
        assert out[1] == 0 and out[13] == MAY_MEET


@pytest.mark.parametrize("vz,proven", [(1.0, True), (-1.0, False)])
def test_separated_needs_the_line_to_miss_the_wall(new_lammps, tmp_path, vz, proven):
    """A singlet 3 d_p above a wall sphere (type 2, at rest, outside the group): moving up it
    can never reach the wall; moving down it can."""
    x = [[0.0, 0.0, 3 * tu.D_P], [0.0, 0.0, 0.0]]
    v = [[0.0, 0.0, vz], [0.0, 0.0, 0.0]]
    lmp = new_lammps()
    lmp.commands_string(spheres_commands(tmp_path / "s.data", x, v, types=[1, 2]))
    out = run_checks(lmp, 1.5)
    assert (out[1] == 3) == proven
    assert out[13] == (PROVEN if proven else MAY_REACH_WALL)


def test_separated_waits_for_the_dimer_energy_the_analytic_decay_gives(new_lammps, tmp_path):
    """The damped dimer at v0 = 4 nm/ns: its internal energy starts above half the break
    energy 1/2 k_s (y_cr - r0)^2 (times Verlet's factor) and ends below it between the
    first and the second check (analytic solution): the run ends at the second check."""
    v0 = 4.0
    e_break = 0.5 * tu.K_S * (tu.Y_CR - tu.D_P) ** 2
    wdt = math.sqrt(2 * tu.K_S / tu.MASS) * DT
    threshold = 0.5 * (1 - wdt ** 2 / 4) * e_break
    energy = [float(dimer_energy(k * CHECK)) * (v0 / V0) ** 2 for k in range(3)]
    assert energy[1] > 1.03 * threshold and energy[2] < 0.97 * threshold, energy
    lmp = new_lammps()
    lmp.commands_string(dimer_commands(tmp_path / "dimer.data", v0=v0, settle=SEP))
    out = run_checks(lmp, 1.5)
    assert out[1] == 0 and out[13] == DIMER_ENERGY
    out = run_checks(lmp, 1.0)
    assert out[1] == 3 and out[2] == pytest.approx(2 * CHECK, abs=DT)


@pytest.mark.parametrize("settle,boundary,message", [
    (SEP, "p f f", "separated yes: the box must not be periodic"),
    ("vrest 1e-3 etol 1 tmax 5 separated 2", "f f f", "Expected boolean parameter"),
])
def test_separated_bad_input_is_named(new_lammps, tmp_path, settle, boundary, message):
    x = [[0.0, 0.0, 0.0], [3 * tu.D_P, 0.0, 0.0]]
    lmp = new_lammps()
    with pytest.raises(Exception, match=re.escape(message)):
        lmp.commands_string(spheres_commands(tmp_path / "s.data", x, np.zeros((2, 3)),
                                             settle=settle, boundary=boundary))
        lmp.command("run 10")


def _impact(tmp_path, nprocs, separated):
    out = tmp_path / f"out_{nprocs}_{separated}"
    variables = {"fam_root": ROOT, "U": 200, "case": 10, "mts": 4, "mts_torsion": 32,
                 "mts_ubdamp": 4, "ufloor": 2, "separated": separated, "out": out}
    proc = run_lmp(ROOT / "inputs" / "impact.in", nprocs=nprocs, variables=variables,
                   cwd=tmp_path, timeout=600)
    assert "ERROR" not in proc.stdout, proc.stdout[-3000:]
    return json.loads((out / "summary.json").read_text())


def test_separated_ends_a_shattered_impact_early_with_the_same_events(tmp_path):
    """Case 10 at 200 m/s shatters the bundled aggregate into singlets that fly off: with
    separated 1 the run ends long before the settled window, with the same bonds broken and
    formed, fragments and wall bonds; 2 ranks end on the same step as 1."""
    full = _impact(tmp_path, 1, 0)
    short = [_impact(tmp_path, n, 1) for n in (1, 2)]
    assert full["end_reason"] == 1 and all(s["end_reason"] == 3 for s in short)
    for key in ("bonds_broken", "bonds_formed", "n_fragments", "wall_bonds_final",
                "bonds_final"):
        assert all(s[key] == full[key] for s in short), key
    assert short[0]["steps"] == short[1]["steps"] < 0.5 * full["steps"]
