"""Per-atom topology capacities of the aggregate data files (docs/aggregates.md, "Data files").

* the generator's ``extra ... per atom`` keep the documented safety margin over the largest
  per-atom counts measured during impacts, and every bundled file carries them;
* overflowing a capacity during an impact is a clear error naming the read_data keyword;
* one impact of the bundled aggregate stays small in memory (it used 0.8 GB per rank).
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import ROOT, needs_plugin, run_lmp
from fam.aggregate.datafile_build import (CAPACITY_MARGIN, EXTRA_CAPACITY, MEASURED_MAX,
                                          aggregate_datafile)
from fam.datafile import read_data, write_data

DECK = ROOT / "inputs" / "impact.in"
AGG = ROOT / "inputs" / "aggregates" / "default.data"
BUNDLED = sorted((ROOT / "inputs" / "aggregates").rglob("*.data")) + sorted(
    (ROOT / "inputs" / "campaigns" / "aggregates_n20").rglob("*.data"))




def test_capacities_keep_the_margin():
    assert set(EXTRA_CAPACITY) == set(MEASURED_MAX)
    for key, cap in EXTRA_CAPACITY.items():
        assert cap >= CAPACITY_MARGIN * MEASURED_MAX[key], key
    # bonds: the geometric bound (kissing number + two wall shells) itself
    cases = json.loads((ROOT / "inputs" / "fam_cases.json").read_text())["conventions"]
    assert EXTRA_CAPACITY["extra bond per atom"] >= cases["z_pp_max"] + cases["z_ps_max"]


def test_generator_writes_the_capacities():
    import numpy as np
    d = aggregate_datafile(np.array([[0.0, 0, 0], [20.0, 0, 0]]), 20.0)
    assert d.extra == EXTRA_CAPACITY


@pytest.mark.parametrize("path", BUNDLED, ids=lambda p: str(p.relative_to(ROOT)))
def test_bundled_files_carry_the_capacities(path):
    assert read_data(path).extra == EXTRA_CAPACITY


# ---------------------------------------------------------------- overflow is a clear error
@needs_plugin
@pytest.mark.parametrize("kind", ["bond", "angle", "dihedral", "improper", "special"])
def test_overflow_names_the_keyword(tmp_path, kind):
    """No spare capacity for ``kind`` (only the file's own largest count, newton_bond on:
    bonds 4, angles 10, dihedrals 14, impropers 7, specials 19): a case-1 impact at 100 m/s
    (measured: 5, 21, 35, 15, 30) must stop with fix fam/topology's message naming the
    read_data keyword."""
    d = read_data(AGG)
    d.extra = dict(EXTRA_CAPACITY)
    d.extra[f"extra {kind} per atom"] = 0
    f = tmp_path / "tight.data"
    write_data(f, d)
    proc = run_lmp(DECK, variables={"fam_root": ROOT, "agg": f, "U": 100, "case": 1,
                                    "seed": 1, "tmax": 1.5, "out": tmp_path / "out"},
                   cwd=tmp_path, timeout=300, check=False)
    text = proc.stdout + proc.stderr
    assert proc.returncode != 0, text[-2000:]
    assert f"increase extra/{kind}/per/atom" in text, text[-2000:]


# ---------------------------------------------------------------- memory of one impact
_PROBE = r"""
import sys
from fam.lmp import new_lammps
lmp = new_lammps(["-log", sys.argv[2], "-screen", "none"], quiet=False)
for k, v in (("fam_root", sys.argv[1]), ("U", 50), ("tmax", 0.05), ("out", sys.argv[3])):
    lmp.command(f"variable {k} index {v}")
lmp.file(sys.argv[1] + "/inputs/impact.in")
print([l for l in open("/proc/self/status") if l.startswith("VmHWM")][0].split()[1])
"""


@needs_plugin
def test_impact_memory(tmp_path):
    proc = subprocess.run([sys.executable, "-c", _PROBE, str(ROOT), str(tmp_path / "log"),
                           str(tmp_path / "out")], capture_output=True, text=True,
                          timeout=300, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr[-2000:]
    hwm_mb = int(proc.stdout.split()[-1]) / 1024
    alloc = [float(m) for m in re.findall(
        r"Per MPI rank memory allocation \(min/avg/max\) = [\d.]+ \| [\d.]+ \| ([\d.]+)",
        (tmp_path / "log").read_text())]
    assert alloc, "no memory report in the log"
    # was 847 MB allocated and 547 MB resident (lmp binary) before the capacities and the
    # reference store were trimmed (docs/aggregates.md)
    assert max(alloc) < 400, alloc
    assert hwm_mb < 250, hwm_mb
