"""``angle/dihedral/improper_style fam every K``: impulse multiple time stepping.

* on steps that are multiples of K the style's forces are K times those of ``every 1``, on
  the other steps zero; the energies are those of ``every 1`` on every step;
* energy conservation with ``every 4``: ``test_damping.py::test_energy_conserved_without_damping``
  (parametrized over every = 1, 4, the same bounds);
* bad settings stop with errors naming the style.
"""

from __future__ import annotations

import numpy as np
import pytest

import forcecase as fc
from fam import lmp as famlmp

SOFT = ("angle", "dihedral", "improper")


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
