"""``angle/dihedral/improper_style fam every K``: impulse multiple time stepping.

* on steps that are multiples of K the style's forces are K times those of ``every 1``, on
  the other steps zero; the energies are those of ``every 1`` on every step;
* a vibrating aggregate with damping off conserves energy with ``every 4`` (relative drift
  below 1e-4 over 1e5 steps, the bound of the every-step test in test_damping.py);
* bad settings stop with errors naming the style.
"""

from __future__ import annotations

import numpy as np
import pytest

import forcecase as fc
import topology_util as tu
from fam import lmp as famlmp

SOFT = ("angle", "dihedral", "improper")
SEMI_STIFF = {"k_b": 1.0, "k_ub": 500.0, "k_t": 0.2, "k_p": 0.2}  # case 11, nano units


@pytest.fixture(scope="module")
def lmp():
    instance = famlmp.new_lammps()
    yield instance
    instance.close()


def _forces_energies(lmp, tmp_path, style, every, steps):
    """Forces and energies of ``style`` alone at x1 on each timestep in ``steps``."""
    rng = np.random.default_rng(41)
    case = fc.hub(rng, 6, 2)
    x1 = case.x0 + np.random.default_rng(42).normal(scale=0.05 * fc.D_P, size=case.x0.shape)
    lmp.command("clear")
    path = case.write(tmp_path / f"{style}{every}.data")
    for cmd in fc.lammps_setup_commands(path, fc.UNITISH):
        if cmd == f"{style}_style fam":
            cmd += f" every {every}"
        lmp.command(cmd)
    lmp.command("run 0")                       # references captured at x0 (step 0 is active)
    fc.scatter_positions(lmp, x1)
    for cmd in fc.coeff_commands(fc.UNITISH, style):
        lmp.command(cmd)
    out = []
    for step in steps:
        lmp.command(f"reset_timestep {step}")
        lmp.command("run 0")
        out.append((fc.gather(lmp, "f"), fc.thermo_energies(lmp)[style]))
    return out


@pytest.mark.parametrize("style", SOFT)
def test_every_weights_the_forces_and_keeps_the_energy(lmp, tmp_path, style):
    steps = [0, 1, 2, 3, 7, 9]
    one = _forces_energies(lmp, tmp_path, style, 1, steps)
    three = _forces_energies(lmp, tmp_path, style, 3, steps)
    scale = np.abs(one[0][0]).max()
    assert scale > 0 and abs(one[0][1]) > 0
    for step, (f1, e1), (f3, e3) in zip(steps, one, three):
        weight = 3.0 if step % 3 == 0 else 0.0
        assert np.abs(f3 - weight * f1).max() <= 1e-12 * scale, (style, step)
        assert e3 == pytest.approx(e1, rel=1e-13), (style, step)


def test_energy_conserved_with_every_4(new_lammps, tmp_path):
    rng = np.random.default_rng(9)
    x, bonds = tu.random_aggregate(8, seed=19)
    types = np.ones(len(x), int)
    v = rng.normal(scale=0.5, size=x.shape)
    v -= v.mean(axis=0)
    f = tmp_path / "e.data"
    tu.make_data(f, x, bonds, types, velocities=v, with_configs=True)
    lmp = new_lammps()
    text = tu.deck(f, coeffs=SEMI_STIFF, dt=1e-4)
    for style in SOFT:
        assert f"{style}_style fam\n" in text
        text = text.replace(f"{style}_style fam\n", f"{style}_style fam every 4\n")
    lmp.commands_string(text)
    out = tmp_path / "etot.txt"
    lmp.command("variable e equal etotal")
    lmp.command(f"fix et all ave/time 10 1 10 v_e file {out} format \" %.15g\"")
    lmp.command("run 100000")
    lmp.command("unfix et")
    e = np.loadtxt(out)[:, 1]
    e0 = e[0]
    nwin = len(e) // 10
    drift = abs(e[-nwin:].mean() - e[:nwin].mean()) / abs(e0)
    assert drift < 1e-4, f"relative drift {drift:.2e}"
    assert np.abs(e - e0).max() / abs(e0) < 1e-3
    assert lmp.get_thermo("pe") > 1e-3 * abs(e0)      # it did vibrate


@pytest.mark.parametrize("args, message", [("every 0", "K must be >= 1"),
                                           ("every", "expected no arguments or 'every K'"),
                                           ("sometimes 2", "expected no arguments or 'every K'")])
@pytest.mark.parametrize("style", SOFT)
def test_bad_every_stops_with_error(new_lammps, style, args, message):
    lmp = new_lammps()
    lmp.commands_string("units nano\natom_style molecular\nregion b block 0 1 0 1 0 1\n"
                        "create_box 1 b bond/types 1 angle/types 1 dihedral/types 1 "
                        "improper/types 1\n")
    with pytest.raises(Exception) as err:
        lmp.command(f"{style}_style fam {args}")
    assert message in str(err.value) and f"{style}_style fam" in str(err.value)
