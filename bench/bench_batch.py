"""Ceiling of advancing several impacts in one LAMMPS instance (benchmark).

The lever: K impacts side by side in one instance (each aggregate over its own wall patch,
far enough apart never to interact) share LAMMPS's per-step overheads (the Verlet loop,
communication, neighbor checks, fix dispatch, thermo), so the cost per impact-step falls if
those overheads dominate.  This script measures that ceiling without building the batching
driver: K identical copies of one aggregate on a square grid (footprints 3 d_p apart) in one data
file, run through inputs/impact.in with the orientation step held at the identity (every
copy touches the wall on the same step: all K are in contact for the whole timed run, the
most favourable case).  The deck's wall covers the footprint of all K.  Reported: loop time
per step and per impact-step, and the gain of K against 1.

    python bench/bench_batch.py                       # K = 1 4 9, U = 1 20 100, cases 1 10
    python bench/bench_batch.py --quick               # K = 1 4, U = 20, case 10, print only
"""

from __future__ import annotations

import argparse
import subprocess
import tempfile
from pathlib import Path

import numpy as np

from common import ROOT, machine, md_table, timing_blocks, write_section, existing_section

GAP_DP = 3.0    # d_p between the footprints of neighbouring copies (the deck's wall margin
                # is 1.5 d_p on every side: the union's wall is about K single walls)
ORIENT = "fam_orient      agg ${seed}"


def replicate(src: Path, k: int, d_p: float, out: Path) -> Path:
    """A data file with k copies of src on a square grid, footprints GAP_DP d_p apart (own
    atom ids; src must be at the case's scale, d_p nm)."""
    from fam.datafile import read_data, write_data

    d = read_data(src)
    side = int(np.ceil(np.sqrt(k)))
    n = d.n
    step = np.ptp(d.x[:, :2], axis=0) + d_p + GAP_DP * d_p
    xs, ids, mol, types = [], [], [], []
    for c in range(k):
        xs.append(d.x + np.array([(c % side) * step[0], (c // side) * step[1], 0.0]))
        ids.append(d.ids + c * n)
        mol.append(d.mol)
        types.append(d.types)
    d.x, d.ids, d.mol, d.types = (np.concatenate(a) for a in (xs, ids, mol, types))
    d.velocities = None
    d.topo = {key: [(r[0], *(a + c * n for a in r[1:])) for c in range(k) for r in rows]
              for key, rows in d.topo.items()}
    d.box = np.array([[d.box[0, 0], d.box[0, 1] + (side - 1) * step[0]],
                      [d.box[1, 0], d.box[1, 1] + (side - 1) * step[1]], d.box[2]])
    write_data(out, d)
    return out


def held_deck(work: Path) -> Path:
    """inputs/impact.in with the random orientation replaced by the identity (a one-atom
    group rotated about itself), so that every copy meets the wall at once."""
    text = (ROOT / "inputs/impact.in").read_text()
    if text.count(ORIENT) != 1:
        raise SystemExit(f"bench_batch: inputs/impact.in no longer has the line '{ORIENT}'")
    text = text.replace(ORIENT, "group fam_one id 1\nfam_orient fam_one ${seed}")
    path = work / "impact_held.in"
    path.write_text(text)
    return path


def run(deck: Path, agg: Path, case: int, U: float, settings: dict, work: Path) -> dict:
    from fam.lmp import lmp_binary, subprocess_env

    cmd = [str(lmp_binary()), "-in", str(deck), "-screen", "none", "-log", "log.lammps",
           "-nocite"]
    for key, val in {"fam_root": ROOT, "agg": agg, "case": case, "U": U, "write_files": 0,
                     "out": work / "out", "timers": "normal", **settings}.items():
        cmd += ["-var", key, str(val)]
    subprocess.run(cmd, cwd=work, env=subprocess_env(), check=False,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    blocks = [b for b in timing_blocks(work / "log.lammps") if b["steps"] > 0]
    if not blocks:
        raise RuntimeError(f"batch run failed in {work}")
    return max(blocks, key=lambda b: b["steps"])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--copies", type=int, nargs="+", default=[1, 4, 9])
    ap.add_argument("--U", type=float, nargs="+", default=[1.0, 20.0, 100.0])
    ap.add_argument("--cases", type=int, nargs="+", default=[1, 10])
    ap.add_argument("--tmax", type=float, default=3.0,
                    help="simulated ns after contact of every run (the end test is off)")
    ap.add_argument("--repeat", type=int, default=2, help="repetitions, minimum kept")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--section", default="batch", type=existing_section())
    ap.add_argument("--no-write", action="store_true", help="print only")
    a = ap.parse_args()
    if a.quick:
        a.copies, a.U, a.cases, a.repeat, a.no_write = [1, 4], [20.0], [10], 1, True

    from fam.aggregate.population import case_dp_df
    from fam.campaign.profiles import load_profile

    profile = load_profile("campaign")

    mach = machine()
    print("#", mach)
    work = Path(tempfile.mkdtemp(prefix="fam-batch-"))
    deck = held_deck(work)
    rows, gains = [], []
    for case in a.cases:
        d_p, d_f = case_dp_df(case)    # nm; the bundled population of the case (paper.json)
        src = ROOT / f"inputs/aggregates/dp{d_p:g}_df{d_f:g}/agg_00.data"
        files = {k: replicate(src, k, d_p, work / f"agg{case}_{k}.data") for k in a.copies}
        for U in a.U:
            settings = {**profile.settings_for(U, d_p),
                        "tmax": a.tmax, "tmin": 0.999 * a.tmax}
            base = None
            for k in a.copies:
                best = None
                for r in range(a.repeat):
                    w = work / f"c{case}_u{U:g}_k{k}_r{r}"
                    w.mkdir()
                    b = run(deck, files[k], case, U, settings, w)
                    if best is None or b["loop"] < best["loop"]:
                        best = b
                per = 1e6 * best["loop"] / best["steps"]
                base = base if base is not None else per
                gains.append(base / (per / k))
                rows.append([case, f"{U:g}", k, best["atoms"], best["steps"], f"{per:.1f}",
                             f"{per / k:.1f}", f"{base / (per / k):.2f}",
                             f"{100 * best.get('Modify', 0) / best['loop']:.0f}"])
                print(rows[-1], flush=True)
    table = md_table(["case", "U m/s", "impacts K", "atoms", "steps", "us/step",
                      "us per impact-step", "gain vs K=1", "% Modify"], rows)
    text = (f"### Several impacts in one instance: the ceiling\n\nMachine: {mach}.\n\n"
            f"Command: `python bench/bench_batch.py` (K copies of the case's agg_00, "
            f"footprints {GAP_DP:g} d_p apart, one deck run with the orientation held so that all K "
            f"touch the wall together; the campaign profile's settings for (case, U); "
            f"{a.tmax:g} ns after contact; best of {a.repeat}).\n\n{table}\n\n"
            f"Largest gain: {max(gains):.2f}.\n")
    print(text)
    if not a.no_write:
        write_section(a.section, text)


if __name__ == "__main__":
    main()
