"""Whole-campaign throughput: a sample of a campaign config run with ``mpirun -np R fam
campaign`` (benchmark, not a timed test).

The sample keeps every case and velocity of the config (and so its cost mix) with
``--aggregates`` aggregates and ``--orientations`` orientations per point; its wall time,
from the launch to the last stored row, is scaled to the full config's number of impacts.
This is the direct projection of the campaign on this machine: driver, MPI farming, store
and analysis included, every case measured (``bench_impact.py`` times cases 1 and 10 only
and stands them for the others).  Several ``--run`` entries (``NAME:CONFIG[:DECK[:PLUGINDIR]]``)
are timed one after another on the same sample, e.g. another deck file or plugin build of
an earlier commit; their observables are compared impact by impact (identical or not).

    python bench/bench_campaign.py --run new:inputs/campaigns/paper.json
    python bench/bench_campaign.py --run spec:inputs/campaigns/paper.json --profile spec=spec \\
        --run campaign:inputs/campaigns/paper.json      # SPEC's settings against the profile
    python bench/bench_campaign.py --run before:inputs/campaigns/paper.json:/tmp/old.in:/tmp/oldplug \\
        --run new:inputs/campaigns/paper.json --section campaign-throughput
"""

from __future__ import annotations

import argparse
import json
import os
import sqlite3
import subprocess
import tempfile
import time
from pathlib import Path

from common import ROOT, machine, md_table, write_section, existing_section


def sample_config(src: Path, out: Path, name: str, aggregates: int, orientations: int,
                  seed: int, profile: str | None = None) -> int:
    """Write the sample config (with ``profile`` instead of the config's own, if given);
    return the number of impacts of the full config."""
    cfg = json.loads(src.read_text())
    if profile is not None:
        cfg["profile"] = profile
    n_agg = cfg["aggregates"].get("count", 1) if isinstance(cfg["aggregates"], dict) \
        else len(cfg["aggregates"])
    full = len(cfg["cases"]) * len(cfg["velocities"]) * n_agg * cfg.get("orientations", 1)
    cfg["name"] = name
    if isinstance(cfg["aggregates"], dict):
        cfg["aggregates"] = dict(cfg["aggregates"], count=aggregates)
    else:
        cfg["aggregates"] = cfg["aggregates"][:aggregates]
    cfg["orientations"] = orientations
    cfg["seed"] = seed
    out.write_text(json.dumps(cfg, indent=1))
    return full


def rows(db: Path) -> dict:
    con = sqlite3.connect(db)
    got = {}
    for case, U, agg, seed, obs in con.execute(
            "select case_id, U, agg_index, seed, observables from impacts"):
        o = json.loads(obs)
        s = o.pop("summary", None) or {}
        got[(case, U, agg, seed)] = (o, s.get("steps"))
    con.close()
    return got


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--run", action="append", required=True,
                    metavar="NAME:CONFIG[:DECK[:PLUGINDIR]]")
    ap.add_argument("--ranks", type=int, default=2)
    ap.add_argument("--aggregates", type=int, default=1)
    ap.add_argument("--orientations", type=int, default=2)
    ap.add_argument("--seed", type=int, default=2031)
    ap.add_argument("--profile", action="append", default=[], metavar="NAME=PROFILE",
                    help="run NAME with speed profile PROFILE instead of its config's")
    ap.add_argument("--section", type=existing_section(),
                    help="rewrite this section of docs/benchmarks.md (new:NAME adds one)")
    a = ap.parse_args()
    profiles = dict(p.split("=", 1) for p in a.profile)

    from fam.lmp import mpirun_binary, subprocess_env

    mach = machine()
    print("#", mach)
    work = Path(tempfile.mkdtemp(prefix="fam-bench-campaign-"))
    table, stores = [], {}
    for spec in a.run:
        parts = spec.split(":")
        name, config = parts[0], (ROOT / parts[1]).resolve()
        cfg = work / f"{name}.json"
        full = sample_config(config, cfg, name, a.aggregates, a.orientations, a.seed,
                             profiles.get(name))
        db = work / f"{name}.sqlite"
        env = subprocess_env()
        if len(parts) > 2 and parts[2]:
            env["FAM_IMPACT_DECK"] = str(Path(parts[2]).resolve())
        if len(parts) > 3 and parts[3]:
            env["FAM_PLUGIN_DIR"] = str(Path(parts[3]).resolve())
        cmd = [str(mpirun_binary()), "-np", str(a.ranks), "fam", "campaign", str(cfg),
               "--db", str(db), "--quiet"]
        t = time.perf_counter()
        proc = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True)
        wall = time.perf_counter() - t
        if proc.returncode != 0:
            raise SystemExit(f"{name}: campaign failed:\n{proc.stderr[-2000:]}")
        got = rows(db)
        stores[name] = got
        n = len(got)
        hours = wall / n * full / 3600
        label = parts[1] + (f" (deck {parts[2]})" if len(parts) > 2 and parts[2] else "") \
            + (f" (profile {profiles[name]})" if name in profiles else "")
        table.append([name, label, n, f"{wall:.1f}", f"{wall / n:.3f}", f"{hours:.1f}"])
        print(f"{name}: {n} impacts in {wall:.1f} s -> {full} impacts in {hours:.1f} h",
              flush=True)
    names = list(stores)
    notes = []
    for other in names[1:]:
        common = set(stores[names[0]]) & set(stores[other])
        same = sum(stores[names[0]][k] == stores[other][k] for k in common)
        notes.append(f"- {other} vs {names[0]}: {same} of {len(common)} impacts with identical "
                     f"observables and step counts.")
    head = ["run", "config", "impacts", "wall s", "wall s per impact",
            f"projected h, full config, {a.ranks} ranks"]
    text = (f"### Whole-campaign throughput (`mpirun -np {a.ranks} fam campaign`, sample of "
            f"{a.aggregates} aggregate(s) x {a.orientations} orientations per case and "
            f"velocity)\n\nMachine: {mach}.\n\nCommand: `python bench/bench_campaign.py "
            + " ".join(f"--run {r}" for r in a.run)
            + "".join(f" --profile {p}" for p in a.profile)
            + (f" --section {a.section}" if a.section else "") + "`.\n\n"
            + md_table(head, table) + "\n\n" + "\n".join(notes) + "\n")
    print(text)
    if a.section:
        write_section(a.section, text)


if __name__ == "__main__":
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    main()
