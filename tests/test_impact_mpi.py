"""One impact on 1 and 2 MPI ranks (wheel route, MPICH) gives the same bonds.

Regression test for a collective-communication bug: fix fam/damping called reverse_comm() only
on ranks that had ghost atoms, which hangs or corrupts messages as soon as one rank has none
(a rank holding only a few wall atoms in a fragmenting impact).
"""

from __future__ import annotations

import re

import pytest

from conftest import ROOT, run_lmp
from fam.datafile import read_data


def _final_bonds(out):
    data = read_data(out / "final.data")
    return sorted((t, min(a, b), max(a, b)) for t, a, b in data.topo.get("bonds", []))


@pytest.mark.parametrize("newton", ["on", "off"])
def test_fragmenting_impact_same_bonds_on_one_and_two_ranks(tmp_path, newton):
    finals = {}
    for nprocs in (1, 2):
        out = tmp_path / f"np{nprocs}"
        # U = 50 m/s fragments case 10 (docs/impact.md); 1 ns covers the breakup; -var
        # newton is not a deck variable, so newton_bond is set through a tiny wrapper deck
        wrapper = tmp_path / f"wrap{nprocs}.in"
        wrapper.write_text(f"newton on {newton}\ninclude {ROOT}/inputs/impact.in\n")
        run_lmp(wrapper, nprocs=nprocs, cwd=ROOT, timeout=600,
                variables={"U": 50, "tmax": 1.0, "out": out, "fam_root": ROOT})
        finals[nprocs] = _final_bonds(out)
    assert len(finals[1]) < 39            # the impact broke bonds
    assert finals[1] == finals[2]


def test_several_ranks_share_the_aggregate(tmp_path):
    """With several ranks the deck keeps the sub-domains cut to share the aggregate's atoms
    (fix balance, the wall weighing 1/1000): defined on 2 ranks, where it leaves a small
    weighted imbalance, and not on 1."""
    for nprocs in (1, 2):
        wrapper = tmp_path / f"wrap{nprocs}.in"
        wrapper.write_text(f"include {ROOT}/inputs/impact.in\n"
                           'if "$(is_defined(fix,fam_bal))" then '
                           '"print \'BALANCE $(f_fam_bal) $(f_fam_bal[3])\'" '
                           'else "print \'BALANCE none\'"\n')
        proc = run_lmp(wrapper, nprocs=nprocs, cwd=ROOT, timeout=600,
                       variables={"U": 20, "out": tmp_path / f"np{nprocs}", "fam_root": ROOT,
                                  "write_files": 0})
        found = re.findall(r"^BALANCE (.*)$", proc.stdout, flags=re.M)
        assert found, proc.stdout[-2000:]
        if nprocs == 1:
            assert found[-1] == "none"             # one rank: nothing to balance
        else:
            now, _before = map(float, found[-1].split())
            assert now <= 1.1, found
