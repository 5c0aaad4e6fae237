"""Impact throughput through the Python campaign driver (benchmark, not a test).

Wall time per complete impact (deck set-up incl. wall, run, in-process analysis) with
fam.campaign.driver.ImpactRunner (one in-process LAMMPS instance, `clear` between impacts),
for the 40-particle aggregates of case 10 (d_p = 20 nm) and case 1 (d_p = 5 nm) at the 14
velocities of the campaign grid (0.1-200 m/s), and the projected time of the full paper campaign (12 cases x 14 velocities x
10 aggregates x 100 orientations = 168 000 impacts) on this machine with 2 ranks (perfect task
farming: one impact per rank at a time).  Also: LAMMPS instance start-up cost, and the
per-section split of the run time (LAMMPS timing breakdown summed over the deck's chunks).

    python bench/bench_impact.py              # 2 cases x 14 speeds x --orient seeds, writes docs
    python bench/bench_impact.py --deck omega_dt=0.5 --section impact-omega0.5   # deck variant
    python bench/bench_impact.py --quick      # case 10 at 10 m/s only, no docs
"""

from __future__ import annotations

import argparse
import json
import statistics
import tempfile
import time
from pathlib import Path

from common import ROOT, machine, md_table, timing_blocks, write_section, existing_section

AGG = {1: ROOT / "inputs/aggregates/dp5_df2.2/agg_00.data",
       10: ROOT / "inputs/aggregates/dp20_df2.2/agg_00.data"}
# which measured case stands for which campaign case (same d_p => same dt, mass, tau_d)
#: the campaign target: the full paper campaign on this 2-core machine, in hours
TARGET_H = 1.0
STANDS_FOR = {1: [1, 2, 3], 10: [6, 7, 8, 9, 10, 11, 12]}   # cases 4, 5 (d_p = 10): geometric mean
CAMPAIGN_SPEEDS = 14
GRID = [0.1, 0.5, 1, 2, 5, 7, 10, 20, 30, 50, 70, 100, 150, 200]   # SPEC.md default grid
PER_CASE_SPEED = 10 * 100


def instance_startup(n: int = 3) -> float:
    from fam.lmp import new_lammps

    best = float("inf")
    for _ in range(n):
        t = time.perf_counter()
        lmp = new_lammps()
        lmp.close()
        best = min(best, time.perf_counter() - t)
    return best


def section_split(runner_workdir: Path, case: int, U: float, seed: int) -> dict:
    """Run the deck once more with a log file and sum the timing breakdown of its runs."""
    from fam.lmp import new_lammps

    log = Path(tempfile.mkdtemp(prefix="fam-bench-imp-")) / "log.lammps"
    out = runner_workdir / f"split_c{case}_u{U:g}"
    lmp = new_lammps(quiet=False, args=["-screen", "none", "-log", str(log), "-nocite"])
    for k, v in {"U": f"{U:g}", "case": case, "agg": AGG[case], "seed": seed, "out": out,
                 "fam_root": ROOT, "timers": "normal"}.items():
        lmp.command(f'variable {k} index "{v}"')
    import os
    old = os.getcwd()
    os.chdir(ROOT)
    t = time.perf_counter()
    try:
        lmp.file(str(ROOT / "inputs" / "impact.in"))
    finally:
        os.chdir(old)
    wall = time.perf_counter() - t
    lmp.close()
    tot = {"wall": wall, "runs": 0, "steps": 0}
    for b in timing_blocks(log):
        tot["runs"] += 1
        tot["steps"] += b["steps"]
        for k, v in b.items():
            if k not in ("procs", "steps", "atoms"):
                tot[k] = tot.get(k, 0.0) + v
    return tot


VARIANTS = {
    "deck default (neighbor bin, wall margin 1 d_p)": ({}, None),
    "wall_margin_dp 0": ({"wall_margin_dp": 0}, None),
    "neighbor nsq": ({}, ("bin", "nsq")),
    "neighbor nsq + wall_margin_dp 0": ({"wall_margin_dp": 0}, ("bin", "nsq")),
}


def variants(case: int, U: float, tmax: float, repeat: int) -> list[list]:
    """Per-step cost of deck variants (short runs, lmp binary, alternated, min kept)."""
    import re
    import subprocess

    from fam.lmp import lmp_binary, subprocess_env

    work = Path(tempfile.mkdtemp(prefix="fam-bench-var-"))
    decks = {}
    src = (ROOT / "inputs" / "impact.in").read_text()
    for name, (_v, sub) in VARIANTS.items():
        text = src
        if sub:
            text = re.sub(r"^(neighbor\s+\S+\s+)bin", r"\g<1>nsq", text, flags=re.M)
        f = work / f"deck{len(decks)}.in"
        f.write_text(text)
        decks[name] = f
    best = {}
    for r in range(repeat):
        for k, (name, (var, _s)) in enumerate(VARIANTS.items()):
            out = work / f"o{k}_{r}"
            log = work / f"log{k}_{r}"
            cmd = [str(lmp_binary()), "-in", str(decks[name]), "-screen", "none", "-log",
                   str(log), "-nocite", "-var", "U", f"{U:g}", "-var", "case", str(case),
                   "-var", "agg", str(AGG[case]), "-var", "out", str(out), "-var", "tmax",
                   f"{tmax:g}", "-var", "fam_root", str(ROOT)]
            for kk, vv in var.items():
                cmd += ["-var", kk, str(vv)]
            t = time.perf_counter()
            subprocess.run(cmd, cwd=ROOT, env=subprocess_env(), check=False,
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            wall = time.perf_counter() - t
            blocks = timing_blocks(log)
            steps = sum(b["steps"] for b in blocks)
            loop = sum(b["loop"] for b in blocks)
            natoms = max((b["atoms"] for b in blocks), default=0)
            us = loop / max(steps, 1) * 1e6
            old = best.get(name)
            if old is None or us < old[0]:
                best[name] = (us, wall - loop, natoms, steps)
    return [[name, v[2], v[3], f"{v[0]:.1f}", f"{v[1]:.2f}"] for name, v in best.items()]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", type=int, nargs="+", default=[10, 1])
    ap.add_argument("--speeds", type=float, nargs="+", default=GRID)
    ap.add_argument("--deck", nargs="*", default=[], metavar="NAME=VALUE",
                    help="deck variables for every impact (e.g. omega_dt=0.5)")
    ap.add_argument("--deck-slow", nargs="*", default=[], metavar="NAME=VALUE",
                    help="further deck variables only for U <= --slow-max (the velocity_deck "
                         "of a campaign config)")
    ap.add_argument("--slow-max", type=float, default=10.0)
    ap.add_argument("--config", help="take the deck variables per (case, U) from this campaign "
                    "config (deck, case_deck, velocity_deck; e.g. inputs/campaigns/paper.json) "
                    "instead of --deck/--deck-slow")
    ap.add_argument("--section", default="impact", type=existing_section(),
                    help="docs/benchmarks.md section to write (new:NAME adds one)")
    ap.add_argument("--orient", type=int, default=1, help="orientation seeds per point")
    ap.add_argument("--split", action="store_true", help="also the timing-section split "
                    "(one extra impact per point with a LAMMPS log)")
    ap.add_argument("--variants", action="store_true", help="only the deck-variant table "
                    "(wall margin, neighbor nsq) on short runs of case 10 at 10 m/s")
    ap.add_argument("--var-U", type=float, default=10.0, help="speed of --variants")
    ap.add_argument("--var-tmax", type=float, default=1.0,
                    help="tmax (ns) of --variants runs; 0 = the whole impact")
    ap.add_argument("--var-repeat", type=int, default=3)
    ap.add_argument("--quick", action="store_true", help="case 10, 10 m/s, one seed")
    ap.add_argument("--write", action="store_true")
    a = ap.parse_args()
    if a.quick:
        a.cases, a.speeds, a.orient = [10], [10.0], 1

    if a.variants:
        mach = machine()
        rows = variants(10, a.var_U, a.var_tmax, a.var_repeat)
        what = f"first {a.var_tmax:g} ns" if a.var_tmax > 0 else "whole impact"
        table = md_table([f"variant (case 10, {a.var_U:g} m/s, {what})", "atoms", "steps",
                          f"us/step (min of {a.var_repeat})", "set-up + analysis s (lmp, outside runs)"],
                         rows)
        print(table)
        if a.write or not a.quick:
            write_section(f"impact-variants-U{a.var_U:g}",
                          f"### Deck variants (per-step cost)\n\nMachine: "
                          f"{mach}.\n\nCommand: `python bench/bench_impact.py --variants "
                          f"--var-U {a.var_U:g} --var-tmax {a.var_tmax:g} --var-repeat "
                          f"{a.var_repeat}` (copies of inputs/impact.in; `lmp` binary).\n\n"
                          f"{table}\n")
        return

    from fam.campaign.config import Task
    from fam.campaign.driver import ImpactRunner

    mach = machine()
    print("#", mach)
    work = Path(tempfile.mkdtemp(prefix="fam-bench-impact-"))
    start = instance_startup()
    runner = ImpactRunner(work)
    deck = dict(kv.split("=", 1) for kv in a.deck)
    deck_slow = dict(kv.split("=", 1) for kv in a.deck_slow)
    cfg = None
    if a.config:
        from fam.campaign.config import CampaignConfig

        # like the other paths of these scripts: from the repository root or bench/
        path = Path(a.config) if Path(a.config).exists() else ROOT / a.config
        cfg = CampaignConfig.load(path)
    rows, per_case, per_case_cpu = [], {}, {}
    for case in a.cases:
        for U in a.speeds:
            walls, cpus, steps, sims, regimes = [], [], [], [], []
            for s in range(a.orient):
                task = Task(index=0, key=f"c{case}_u{U:g}_s{s}", case=case, U=U,
                            agg=str(AGG[case]), agg_index=0, orientation=s, seed=s + 1,
                            deck=(cfg.deck_for(case, U) if cfg is not None else
                                  {**deck, **(deck_slow if U <= a.slow_max else {})}))
                t, c = time.perf_counter(), time.process_time()
                row = runner.run(task)
                walls.append(time.perf_counter() - t)
                cpus.append(time.process_time() - c)
                summ = (row["observables"] or {}).get("summary") or {}
                steps.append(summ.get("steps", 0))
                sims.append(summ.get("t_simulated", 0.0))
                regimes.append(row.get("regime"))
                print(f"case {case} U {U:g} seed {s + 1}: {walls[-1]:.2f} s, "
                      f"{steps[-1]} steps, {sims[-1]:.3g} ns, {regimes[-1]}", flush=True)
            w = statistics.mean(walls)
            st = statistics.mean(steps)
            cpu = statistics.mean(cpus)
            per_case.setdefault(case, []).append(w)
            per_case_cpu.setdefault(case, []).append(cpu)
            rows.append([case, f"{U:g}", a.orient, f"{w:.2f}", f"{cpu:.2f}",
                         f"{st:.0f}", f"{statistics.mean(sims):.3g}",
                         f"{w / max(st, 1) * 1e6:.0f}", ",".join(sorted(set(map(str, regimes))))])
    runner.close()
    table = md_table(["case", "U m/s", "impacts", "wall s/impact (mean)", "CPU s/impact",
                      "steps",
                      "simulated ns", "us/step (wall)", "regimes"], rows)
    print(table)
    # projection
    proj_lines = []
    for label, pc in (("wall time (as measured, loaded machine)", per_case),
                      ("CPU time (what an otherwise idle 2-core machine would take)",
                       per_case_cpu)):
        mean_case = {c: statistics.mean(v) for c, v in pc.items()}
        if not (1 in mean_case and 10 in mean_case):
            continue
        dp10 = (mean_case[1] * mean_case[10]) ** 0.5
        total = (mean_case[1] * 3 + dp10 * 2 + mean_case[10] * 7) * CAMPAIGN_SPEEDS * PER_CASE_SPEED
        hours = total / 2 / 3600
        proj_lines.append(
            f"- Projection from {label}: velocity-averaged cost (mean over the measured speeds) case 1 = "
            f"{mean_case[1]:.2f} s (stands for cases 1-3), case 10 = {mean_case[10]:.2f} s "
            f"(cases 6-12), cases 4-5 (d_p = 10 nm) the geometric mean {dp10:.2f} s; "
            f"168 000 impacts = {total:.3g} core-s = **{hours:.1f} h on 2 ranks** "
            + (f"(target {TARGET_H:g} h: met; a proxy, see bench_campaign.py for every case)."
               if hours <= TARGET_H else f"(target {TARGET_H:g} h: needs {hours / TARGET_H:.1f}x)."))
    split_rows = []
    if a.split:
        for case in a.cases:
            for U in a.speeds:
                t = section_split(work, case, U, 1)
                loop = t.get("loop", 0.0)
                split_rows.append([case, f"{U:g}", t["runs"], t["steps"], f"{t['wall']:.2f}",
                                   f"{loop:.2f}"] +
                                  [f"{100 * t.get(k, 0) / max(loop, 1e-12):.0f}%"
                                   for k in ("Pair", "Bond", "Neigh", "Comm", "Modify",
                                             "Output", "Other")])
        split = md_table(["case", "U", "runs", "steps", "deck wall s", "sum loop s", "Pair",
                          "Bond", "Neigh", "Comm", "Modify", "Output", "Other"], split_rows)
        print(split)
    print("\n".join(proj_lines))
    print(f"LAMMPS instance start-up + close (in-process, with plugin): {start * 1e3:.0f} ms")
    opts = (" --split" if a.split else "") + ("" if a.speeds == GRID else " --speeds " +
                                               " ".join(f"{u:g}" for u in a.speeds))
    if deck:
        opts += " --deck " + " ".join(a.deck)
    if deck_slow:
        opts += " --deck-slow " + " ".join(a.deck_slow) + f" --slow-max {a.slow_max:g}"
    if cfg is not None:
        opts += f" --config {a.config}"
    if a.section != "impact":
        opts += f" --section {a.section}"
    title = "## 2. Impact throughput" if a.section == "impact" else "### Impact throughput"
    text = (f"{title} (40-particle aggregates, Python driver"
            f"{', deck ' + ', '.join(a.deck) if deck else ''}"
            f"{'; for U <= %g m/s also ' % a.slow_max + ', '.join(a.deck_slow) if deck_slow else ''}"
            f"{', deck settings of ' + a.config if cfg is not None else ''})\n\n"
            f"Machine: {mach}.\n\nCommand: `python bench/bench_impact.py"
            f"{opts}` (fam.campaign.driver.ImpactRunner, one "
            f"in-process LAMMPS instance, `clear` between impacts; wall time includes deck "
            f"set-up, wall, run and analysis; aggregates {AGG[10].relative_to(ROOT)} and "
            f"{AGG[1].relative_to(ROOT)}).\n\n{table}\n\n" + "\n".join(proj_lines) +
            f"\n\nLAMMPS instance start-up + close: {start * 1e3:.0f} ms.\n")
    if not a.quick or a.write:
        write_section(a.section, text)
        if split_rows:
            write_section("impact-split", f"### Where the run time goes (one impact per point, "
                          f"seed 1)\n\nMachine: {mach}.\n\nCommand: `python "
                          f"bench/bench_impact.py --split` (sum of the LAMMPS timing breakdowns "
                          f"of the deck's chunk runs; in-process).\n\n{split}\n")


if __name__ == "__main__":
    main()
