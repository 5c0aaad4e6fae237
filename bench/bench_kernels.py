"""Kernel cost of the FAM bonded styles against the closest stock LAMMPS styles (benchmark).

Same data file (a `fam generate --topology` aggregate), same LAMMPS instance: for every kind
(bond, angle, dihedral, improper) one style is active and the other kinds use the `zero`
style; atoms do not move (no integrator), so every step is one force evaluation on a fixed
topology and neighbor list.  The cost per interaction per step is the `Bond` section of the
LAMMPS timing breakdown (it covers all bonded styles) / (steps x interactions); styles are run
alternately `--repeat` times and the minimum is kept (robust to a loaded machine).
`--callgrind` also counts instructions (load-independent) of each style's compute() with
valgrind --tool=callgrind on the `lmp` binary.

    python bench/bench_kernels.py                  # N = 10 000, timer + callgrind, writes docs
    python bench/bench_kernels.py --steps 2000     # the docs/benchmarks.md table (~15 min loaded)
    python bench/bench_kernels.py --n 100000 --no-callgrind
    python bench/bench_kernels.py --quick          # N = 2000, few steps, no docs
    python bench/bench_kernels.py --kinds improper # only these kinds, no docs
"""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
import tempfile
from pathlib import Path

from common import ROOT, aggregate, machine, md_table, timing_blocks, write_section

# kind -> [(label, style, coeff args, callgrind function name)]; first entry = FAM
STYLES = {
    "bond": [("fam", "fam", "* 88934.6 20 20.0759", "BondFAM::compute"),
             ("harmonic", "harmonic", "* 88934.6 20", "BondHarmonic::compute")],
    "angle": [("fam", "fam", "* 0.001 50", "AngleFAM::compute"),
              ("cosine/squared", "cosine/squared", "* 0.001 120", "AngleCosineSquared::compute"),
              ("charmm (harmonic+UB)", "charmm", "* 0.001 120 50 35", "AngleCharmm::compute")],
    "dihedral": [("fam", "fam", "* 0.002", "DihedralFAM::compute"),
                 ("nharmonic n=3", "nharmonic", "* 3 0.001 0.001 0.001",
                  "DihedralNHarmonic::compute"),
                 ("quadratic", "quadratic", "* 0.002 120", "DihedralQuadratic::compute")],
    "improper": [("fam (3 terms)", "fam", "* 2e-5", "ImproperFAM::compute"),
                 ("umbrella (1 term)", "umbrella", "* 2e-5 10", "ImproperUmbrella::compute")],
}
ZERO = {"bond": "bond_style zero\nbond_coeff *", "angle": "angle_style zero\nangle_coeff *",
        "dihedral": "dihedral_style zero\ndihedral_coeff *",
        "improper": "improper_style zero\nimproper_coeff *"}
COUNT = {"bond": "nbonds", "angle": "nangles", "dihedral": "ndihedrals",
         "improper": "nimpropers"}


def setup_lines(data: Path) -> list[str]:
    return ["units nano", "atom_style molecular", "boundary f f f", "atom_modify sort 0 0.0",
            f"read_data {data}", "special_bonds lj 0 1 1", "pair_style zero 20.1",
            "pair_coeff * *", "neighbor 4.0 bin", "neigh_modify delay 0 every 1 check yes",
            "bond_style fam", "bond_coeff * 88934.6 20 20.0759",
            "angle_style fam", "angle_coeff * 0.001 50",
            "dihedral_style fam", "dihedral_coeff * 0.002",
            "improper_style fam", "improper_coeff * 2e-5",
            "thermo_style custom step", "thermo_modify norm no",
            "run 0 post no"]   # FAM styles capture their reference values here


def only(kind: str, style: str, coeff: str) -> list[str]:
    lines = []
    for k in ZERO:    # every kind, also those left out by --kinds
        if k == kind:
            lines += [f"{k}_style {style}", f"{k}_coeff {coeff}"]
        else:
            lines += ZERO[k].splitlines()
    return lines


def timer_bench(data: Path, steps: int, repeat: int) -> dict:
    from fam.lmp import new_lammps

    log = Path(tempfile.mkdtemp(prefix="fam-bench-")) / "log.lammps"
    lmp = new_lammps(quiet=False, args=["-screen", "none", "-log", str(log), "-nocite"])
    for c in setup_lines(data):
        lmp.command(c)
    counts = {k: int(lmp.extract_global(v)) for k, v in COUNT.items()}
    natoms = int(lmp.get_natoms())
    order = []
    for _ in range(repeat):
        for kind, styles in STYLES.items():
            for label, style, coeff, _fn in styles:
                for c in only(kind, style, coeff):
                    lmp.command(c)
                lmp.command(f"run {steps}")
                order.append((kind, label))
    # one more: all zero (baseline of the Bond timer)
    for c in only("bond", "zero", "*"):
        lmp.command(c)
    lmp.command(f"run {steps}")
    order.append(("none", "zero"))
    lmp.close()
    blocks = timing_blocks(log)[-len(order):]
    best: dict = {}
    for (kind, label), b in zip(order, blocks):
        key = (kind, label)
        best[key] = min(best.get(key, float("inf")), b.get("Bond", float("nan")))
    return {"best": best, "counts": counts, "natoms": natoms, "steps": steps}


def _callgrind_ir(data: Path, steps: int) -> tuple[dict, subprocess.Popen, Path]:
    from fam.lmp import lmp_binary, subprocess_env

    work = Path(tempfile.mkdtemp(prefix="fam-cg-"))
    lines = setup_lines(data)
    for kind, styles in STYLES.items():
        for _label, style, coeff, _fn in styles:
            lines += only(kind, style, coeff) + [f"run {steps} post no"]
    (work / "in.cg").write_text("\n".join(lines) + "\n")
    out = work / "callgrind.out"
    cmd = ["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}",
           str(lmp_binary()), "-in", "in.cg", "-screen", "none", "-log", "log.lammps",
           "-nocite"]
    # (lmp may segfault at exit under valgrind, after the runs: plugin unloading)
    proc = subprocess.Popen(cmd, cwd=work, env=subprocess_env(),
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return {}, proc, work


def _parse_ir(work: Path) -> dict:
    if "Total wall time" not in (work / "log.lammps").read_text():
        raise RuntimeError(f"callgrind run failed, see {work}")
    ann = subprocess.run(["callgrind_annotate", "--inclusive=yes", "--threshold=100",
                          str(work / "callgrind.out")],
                         capture_output=True, text=True, check=True).stdout
    ir = {}
    for line in ann.splitlines():
        m = re.match(r"\s*([\d,]+)\s+.*?LAMMPS_NS::(\w+::compute)\(int, int\)", line)
        if m:
            ir[m[2]] = ir.get(m[2], 0) + int(m[1].replace(",", ""))
    return ir


def callgrind_bench(data: Path, steps: int) -> dict:
    """Inclusive instructions of every style's compute() for `steps` and `2 steps` steps per
    style (two valgrind runs side by side); the difference / steps is the per-step cost with
    every one-time cost (reference capture, lazy row initialisation, per-run list build)
    cancelled."""
    _, p1, w1 = _callgrind_ir(data, steps)
    _, p2, w2 = _callgrind_ir(data, 2 * steps)
    p1.wait()
    p2.wait()
    a, b = _parse_ir(w1), _parse_ir(w2)
    ir = {k: b[k] - a.get(k, 0) for k in b}
    return {"ir": ir, "calls": steps, "file": str(w2 / "callgrind.out")}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=10000, help="aggregate size (default 10 000)")
    ap.add_argument("--steps", type=int, default=400, help="steps per timed run")
    ap.add_argument("--repeat", type=int, default=5, help="alternating repetitions (min kept)")
    ap.add_argument("--cg-steps", type=int, default=20, help="steps per callgrind run")
    ap.add_argument("--no-callgrind", action="store_true")
    ap.add_argument("--quick", action="store_true", help="N = 2000, 50 steps, 2 repeats")
    ap.add_argument("--write", action="store_true", help="write docs/benchmarks.md even "
                    "with --quick or --kinds (default: written unless --quick/--kinds)")
    ap.add_argument("--kinds", default=None,
                    help="comma list of kinds to measure (bond,angle,dihedral,improper; "
                    "default all); a partial table is not written unless --write")
    a = ap.parse_args()
    if a.kinds:
        keep = [k.strip() for k in a.kinds.split(",") if k.strip()]
        bad = [k for k in keep if k not in STYLES]
        if bad:
            ap.error(f"unknown kind(s) {bad}; choose from {list(STYLES)}")
        for k in list(STYLES):
            if k not in keep:
                del STYLES[k]
    if a.quick:
        a.n, a.steps, a.repeat, a.cg_steps = 2000, 50, 2, 5
    data = aggregate(a.n)
    mach = machine()
    print("#", mach)
    t = timer_bench(data, a.steps, a.repeat)
    cg = None if a.no_callgrind else callgrind_bench(data, a.cg_steps)
    counts, steps = t["counts"], t["steps"]
    base = t["best"].get(("none", "zero"), 0.0)
    rows = []
    for kind, styles in STYLES.items():
        fam_ns = fam_ir = None
        for label, _style, _coeff, fn in styles:
            s = t["best"][(kind, label)]
            ns = (s - base) * 1e9 / (steps * max(counts[kind], 1))
            irc = None
            if cg is not None:
                key = fn
                irc = cg["ir"].get(key)
                irc = irc / (cg["calls"] * max(counts[kind], 1)) if irc else None
            if fam_ns is None:
                fam_ns, fam_ir = ns, irc
            rows.append([kind, label, counts[kind], f"{ns:.1f}",
                         f"{fam_ns / ns:.2f}" if ns > 0 else "-",
                         f"{irc:.0f}" if irc else "-",
                         f"{fam_ir / irc:.2f}" if (irc and fam_ir) else "-"])
    header = ["kind", "style", "interactions", "ns/interaction/step (timer, min)",
              "FAM/stock (timer)", "instr/interaction/step (callgrind)", "FAM/stock (instr)"]
    table = md_table(header, rows)
    print(table)
    cmd = ("python bench/bench_kernels.py" + (f" --n {a.n}" if a.n != 10000 else "") +
           (f" --steps {a.steps}" if a.steps != 400 else "") +
           (f" --repeat {a.repeat}" if a.repeat != 5 else ""))
    text = (f"## 1. Kernel cost per interaction (N = {t['natoms']} aggregate, d_p = 20 nm, "
            f"D_f = 2.2)\n\nMachine: {mach}.\n\nCommand: `{cmd}` (timer: {a.repeat} alternating "
            f"repetitions of {steps} steps, minimum kept, all-zero-styles baseline "
            f"{base * 1e3:.2f} ms subtracted; callgrind: inclusive instructions of `compute()` "
            f"in a run of {2 * a.cg_steps} minus a run of {a.cg_steps} steps per style, / "
            f"{a.cg_steps}: one-time costs (reference capture, lazy row initialisation, "
            f"per-run reference-list build) cancel).\n\n{table}\n")
    if (not a.quick and not a.kinds) or a.write:
        write_section(f"kernels-{a.n}", text)


if __name__ == "__main__":
    main()
