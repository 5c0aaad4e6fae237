"""Time per step against N (40 to 1e5 particles) and MPI ranks (1, 2) (benchmark).

A free aggregate (no wall; `--impact` below runs the deck with its wall) with everything an
impact step does: bond/angle/dihedral/improper_style fam (case 10),
fix fam/topology (breaking + contact search), fix fam/damping, fix nve, the deck's neighbor
and comm settings; random internal velocities (300 K, ~1 m/s) so the aggregate vibrates.
Runs the `lmp` binary (`mpirun -np R` for R ranks), parses the LAMMPS timing breakdown, and
reports us/step and us/(particle step).  N = 40 is inputs/aggregates/default.data; larger N
are `fam generate --topology` aggregates (cached); 1e5 is 10 disjoint copies of the 1e4
aggregate (`read_data ... add append shift`) unless --gen100k (one generated 1e5 aggregate,
about 4 min to generate on 2026-12-22).  Each timed run is `--work` particle-steps (default
4e7: 400 steps at 1e5; shorter runs at 1e5 vary more between repetitions).

    python bench/bench_scaling.py --gen100k       # N = 40, 1e3, 1e4, 1e5 x ranks 1, 2
    python bench/bench_scaling.py --quick         # N = 40, 1e3, 1 rank, no docs

`--impact` times whole impacts instead: inputs/impact.in (with its wall, fix fam/settle and
`tmax`) for each N and rank count, us per (aggregate particle step), and checks that every
rank count gives the same bond events (the deck's `events.txt`: step, atoms, type, kind) as
1 rank:

    python bench/bench_scaling.py --impact --sizes 1000 10000 --ranks 1 2 --tmax 0.5
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from common import ROOT, aggregate, machine, md_table, timing_blocks, write_section

CASE10 = dict(ks=88934.60049, r0=20, ycr=20.07588584, kps=144041.8056, r0ps=12.5,
              ycrps=12.59370674, kb=0.001, kub=50, kt=0.002, kp=2e-05, fpp=13.36478669,
              fub=0.1336478669, fps=8.107136145, dt=0.00038, dp=20.0)


def deck(files: list[tuple[Path, float]], steps: int, neigh: str, temp: float,
         sort: str = "0 0.0") -> str:
    p = CASE10
    lines = ["units nano", "atom_style molecular", "boundary m m m",
             f"atom_modify sort {sort}"]
    for k, (f, shift) in enumerate(files):
        if k == 0:
            lines.append(f"read_data {f}")
        else:
            lines.append(f"read_data {f} add append shift {shift} 0 0")
    lines += [
        "group agg type 1",
        "special_bonds lj 0 1 1",
        f"pair_style zero {p['ycr']}", "pair_coeff * *",
        f"neighbor {0.2 * p['dp']} {neigh}",
        "neigh_modify delay 0 every 1 check yes exclude type 2 2",
        f"comm_modify cutoff {3 * p['ycr'] + 0.2 * p['dp']} vel yes",
        "bond_style fam", f"bond_coeff 1 {p['ks']} {p['r0']} {p['ycr']}",
        f"bond_coeff 2 {p['kps']} {p['r0ps']} {p['ycrps']}",
        "angle_style fam", f"angle_coeff * {p['kb']} {p['kub']}",
        "dihedral_style fam", f"dihedral_coeff * {p['kt']}",
        "improper_style fam", f"improper_coeff * {p['kp']}",
        f"timestep {p['dt']}",
        (f"velocity agg create {temp:g} 4928459 dist gaussian mom yes rot yes" if temp > 0
         else "velocity agg set 0 0 0"),
        "fix topo all fam/topology 1",
        f"fix damp all fam/damping {p['fpp']} {p['fub']} {p['fps']}",
        "fix nve agg nve",
        "thermo_style custom step atoms bonds f_topo[1] f_topo[2]",
        "thermo_modify norm no lost ignore", f"thermo {steps}",
        "run 10",                       # set-up, reference capture, first neighbor build
        f"run {steps}",
    ]
    return "\n".join(lines) + "\n"


def run_one(files, steps: int, ranks: int, neigh: str = "bin", temp: float = 300.0,
            sort: str = "0 0.0") -> dict:
    from fam.lmp import lmp_binary, mpirun_binary, subprocess_env

    work = Path(tempfile.mkdtemp(prefix="fam-scal-"))
    (work / "in.scal").write_text(deck(files, steps, neigh, temp, sort))
    cmd = [str(lmp_binary()), "-in", "in.scal", "-screen", "none", "-log", "log.lammps",
           "-nocite"]
    if ranks > 1:
        cmd = [str(mpirun_binary()), "-np", str(ranks)] + cmd
    subprocess.run(cmd, cwd=work, env=subprocess_env(), check=False,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    blocks = timing_blocks(work / "log.lammps")
    if len(blocks) < 2:
        raise RuntimeError(f"scaling run failed in {work}")
    b = blocks[-1]
    # topology events (bonds broken + formed) during the timed run, from its thermo rows
    rows = []
    for line in (work / "log.lammps").read_text().splitlines():
        p = line.split()
        if len(p) == 5 and all(t.lstrip("-").replace(".", "").isdigit() for t in p):
            rows.append([float(t) for t in p])
    start = [r for r in rows if r[0] == 10.0]      # first row of the timed run (step 10)
    b["events"] = (int(rows[-1][3] + rows[-1][4] - start[-1][3] - start[-1][4])
                   if rows and start else -1)
    shutil.rmtree(work, ignore_errors=True)        # kept only when the run failed
    return b


def run_impact(agg: Path, ranks: int, U: float, tmax: float, case: int = 10) -> dict:
    """One impact through inputs/impact.in (lmp binary): loop time, steps, aggregate size,
    wall size and the bond events (list of (step, atom1, atom2, type, kind))."""
    import json

    from fam.lmp import lmp_binary, mpirun_binary, subprocess_env

    work = Path(tempfile.mkdtemp(prefix="fam-scal-impact-"))
    cmd = [str(lmp_binary()), "-in", str(ROOT / "inputs/impact.in"), "-screen", "none",
           "-log", "log.lammps", "-nocite"]
    for k, v in (("fam_root", ROOT), ("agg", agg), ("case", case), ("U", U), ("tmax", tmax),
                 ("write_files", 0), ("dump", 1), ("dump_every", 10 ** 9), ("out", work / "out")):
        cmd += ["-var", k, str(v)]
    if ranks > 1:
        cmd = [str(mpirun_binary()), "-np", str(ranks)] + cmd
    # the largest resident set of any rank: a child Python runs the command and reports
    # RUSAGE_CHILDREN (max over all processes it waited for, transitively: mpirun's ranks)
    probe = ("import resource, subprocess, sys; subprocess.run(sys.argv[1:], "
             "stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL); "
             "print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)")
    out = subprocess.run([sys.executable, "-c", probe] + cmd, cwd=work, env=subprocess_env(),
                         check=False, capture_output=True, text=True)
    rss_mb = int(out.stdout.split()[-1]) / 1024 if out.stdout.split() else float("nan")
    blocks = [b for b in timing_blocks(work / "log.lammps") if b["steps"] > 0]
    summary = work / "out" / "summary.json"
    if not blocks or not summary.is_file():
        raise RuntimeError(f"impact run failed in {work}")
    b = max(blocks, key=lambda x: x["steps"])
    d = json.loads(summary.read_text())
    events = [tuple(line.split()[i] for i in (0, 2, 3, 4, 5))
              for line in (work / "out" / "events.txt").read_text().splitlines()
              if line.strip() and not line.startswith("#")]
    res = {"loop": b["loop"], "steps": b["steps"], "cpu_frac": b.get("cpu_frac", 1.0),
            "n": d["n_particles"], "n_wall": d["n_wall"], "events": events,
            "rss_mb": rss_mb, "lammps_mb": _lammps_memory(work / "log.lammps")}
    shutil.rmtree(work, ignore_errors=True)        # kept only when the run failed
    return res


def _lammps_memory(log: Path) -> float:
    """LAMMPS's own count of allocated memory per rank (the largest "Per MPI rank memory
    allocation" max of the log), MB: what it allocated, not what is resident."""
    vals = [float(m.group(1)) for m in re.finditer(
        r"Per MPI rank memory allocation \(min/avg/max\) = [0-9.eE+]+ \| [0-9.eE+]+ \| "
        r"([0-9.eE+]+)",
        log.read_text())]
    return max(vals) if vals else float("nan")


def main_impact(a) -> None:
    mach = machine()
    print("#", mach)
    rows = []
    for n in a.sizes:
        agg = ROOT / "inputs/aggregates/default.data" if n == 40 else aggregate(n)
        ref = None
        for r in a.ranks:
            best = None
            for _ in range(a.repeat):
                b = run_impact(agg, r, a.U, a.tmax)
                if best is None or b["loop"] < best["loop"]:
                    best = b
            if ref is None:
                ref = best
            same = "yes" if best["events"] == ref["events"] else "NO"
            per = best["loop"] / (best["steps"] * best["n"]) * 1e6
            rows.append([best["n"], best["n_wall"], r, best["steps"], len(best["events"]), same,
                         f"{best['loop']:.2f}", f"{per:.3f}",
                         f"{per * best['cpu_frac'] * r:.3f}",
                         f"{ref['loop'] / best['loop']:.2f}", f"{best['rss_mb']:.0f}",
                         f"{best['lammps_mb']:.0f}", f"{os.getloadavg()[0]:.1f}"])
            print(rows[-1], flush=True)
    table = md_table(["N", "wall atoms", "ranks", "steps", "bond events", "events = 1 rank",
                      "loop (s)", "wall us/(particle step)", "CPU us/(particle step)",
                      "speed-up (loop 1 rank / loop)", "max RSS per rank (MB)",
                      "LAMMPS's memory count per rank (MB)", "load (1 min)"], rows)
    print(table)
    text = (f"### 3b. Whole impacts: inputs/impact.in vs N and MPI ranks (case 10, U = {a.U:g} "
            f"m/s, tmax {a.tmax:g} ns)\n\nMachine: {mach}.\n\nCommand: `python "
            f"bench/bench_scaling.py --impact --sizes {' '.join(map(str, a.sizes))} --ranks "
            f"{' '.join(map(str, a.ranks))} --repeat {a.repeat} --U {a.U:g} --tmax {a.tmax:g}` "
            "(lmp binary, `mpirun -np R`, loop time of the deck's run, best of "
            f"{a.repeat}; per particle step = per aggregate particle: the wall does not move; "
            "events = the deck's events.txt, step, atoms, type and kind of every bond "
            "event, compared with 1 rank; max RSS = the largest resident set of any rank, "
            "against LAMMPS's own count of what it allocated).\n\n" + table + "\n")
    if not a.quick and not a.no_write:
        write_section("scaling-impact", text)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[40, 1000, 10000, 100000])
    ap.add_argument("--ranks", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--work", type=float, default=4e7,
                    help="particle-steps per timed run (steps = max(20, work/N))")
    ap.add_argument("--repeat", type=int, default=2, help="repetitions, minimum kept")
    ap.add_argument("--gen100k", action="store_true",
                    help="generate a true 1e5 aggregate instead of 10 copies of 1e4")
    ap.add_argument("--neigh", default="bin", help="neighbor style (bin | nsq)")
    ap.add_argument("--temp", type=float, default=300.0,
                    help="initial temperature (K) of the internal motion; 0 = static aggregate "
                         "(no topology events: the pure per-step cost)")
    ap.add_argument("--sort", default="0 0.0",
                    help="atom_modify sort arguments (FREQ BINSIZE; default '0 0.0': never)")
    ap.add_argument("--impact", action="store_true",
                    help="time whole impacts through inputs/impact.in (see module doc)")
    ap.add_argument("--U", type=float, default=20.0, help="--impact: speed (m/s)")
    ap.add_argument("--tmax", type=float, default=0.5,
                    help="--impact: simulated time after contact (ns)")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--write", action="store_true")
    ap.add_argument("--no-write", action="store_true", help="print only")
    a = ap.parse_args()
    if a.impact:
        main_impact(a)
        return
    if a.quick:
        a.sizes, a.ranks, a.work, a.repeat = [40, 1000], [1], 4e5, 1
    mach = machine()
    print("#", mach)
    rows = []
    base = None
    for n in a.sizes:
        if n == 40:
            files = [(ROOT / "inputs/aggregates/default.data", 0.0)]
        elif n == 100000 and not a.gen100k:
            f = aggregate(10000)
            files = [(f, 4000.0 * k) for k in range(10)]
        else:
            files = [(aggregate(n), 0.0)]
        steps = max(20, int(a.work / n))
        for r in a.ranks:
            best = None
            for _ in range(a.repeat):
                b = run_one(files, steps, r, a.neigh, a.temp, a.sort)
                if best is None or (b["loop"] * b.get("cpu_frac", 1.0) <
                                    best["loop"] * best.get("cpu_frac", 1.0)):
                    best = b
            us = best["loop"] / best["steps"] * 1e6
            per = us / best["atoms"]
            cpu_per = per * best.get("cpu_frac", float("nan"))
            if r == 1 and base is None:
                base = (n, per)
            split = " / ".join(f"{100 * best.get(k, 0) / best['loop']:.0f}"
                               for k in ("Bond", "Neigh", "Comm", "Modify", "Other"))
            rows.append([best["atoms"], r, best["steps"], best["events"], f"{us:.1f}",
                         f"{per:.3f}", f"{cpu_per:.3f}", split])
            print(rows[-1], flush=True)
    table = md_table(["N", "ranks", "steps", "topology events", "us/step (wall)",
                      "wall us/(particle step)", "CPU us/(particle step) (wall x CPU use)",
                      "% Bond / Neigh / Comm / Modify / Other"], rows)
    print(table)
    title = "## 3. Scaling" if a.temp > 0 else "### 3a. The same scaling without motion"
    text = (f"{title}: time per step vs N and MPI ranks (free aggregate, case 10 "
            f"styles + fam/topology + fam/damping + nve, `neighbor 4 {a.neigh}`, "
            f"{'internal motion ' + format(a.temp, 'g') + ' K' if a.temp > 0 else 'static: no motion, no topology events'})\n\n"
            f"Machine: {mach}.\n\nCommand: `python bench/bench_scaling.py --temp {a.temp:g}"
            f"{' --gen100k' if a.gen100k else ''} --work {a.work:g}` "
            f"(lmp binary, `mpirun -np R`, loop time of the timed run, best of {a.repeat}; "
            + ("1e5 = one generated aggregate of 10^5 particles"
               if a.gen100k else "1e5 = 10 disjoint copies of the 1e4 aggregate")
            + f").\n\n{table}\n")
    if (not a.quick or a.write) and not a.no_write:
        write_section(f"scaling-{a.neigh}-T{a.temp:g}", text)


if __name__ == "__main__":
    main()
