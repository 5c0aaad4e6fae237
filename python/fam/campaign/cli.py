"""``fam campaign CONFIG --db results.sqlite [--export csv|parquet] [--limit N]``.

Runs every pending impact of a campaign config (resumable: finished tasks are skipped),
with a progress bar (rate, ETA), then prints the per-(case, U) table of means and standard
deviations.  Under ``mpirun -np K`` the tasks are farmed out over K ranks
(:mod:`fam.campaign.mpi`).  ``--summary`` prints the table of an existing store only.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "campaign", help="run a campaign of impacts into a results store (MPI-parallel)",
        description="Cases x velocities x aggregates x orientations through inputs/impact.in "
                    "in-process; one row per impact in an SQLite store; resumable.")
    p.add_argument("config", help="campaign config JSON (see docs/campaign.md)")
    p.add_argument("--db", required=True, help="SQLite results store")
    p.add_argument("--workdir", help="scratch folder for per-impact output (<db>.work)")
    p.add_argument("--keep", action="store_true", help="keep per-impact initial/final data")
    p.add_argument("--limit", type=int, help="run at most N pending impacts, then stop")
    p.add_argument("--export", action="append", choices=("csv", "parquet"), default=[],
                   help="also write <db>.csv / <db>.parquet (repeatable)")
    p.add_argument("--summary", action="store_true", help="only print the table of --db")
    p.add_argument("--json", action="store_true", help="print the table as JSON")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--serial", action="store_true", help="ignore MPI even under mpirun")
    p.add_argument("--fresh-instance", action="store_true",
                   help="new in-process LAMMPS instance per impact instead of 'clear'")
    p.set_defaults(func=run)


def run(args) -> int:
    from fam.campaign.config import CampaignConfig
    from fam.campaign.mpi import run_campaign
    from fam.campaign.stats import format_table, group_stats
    from fam.campaign.store import ResultStore

    cfg = CampaignConfig.load(args.config)
    info = {}
    if not args.summary:
        info = run_campaign(cfg, args.db, workdir=args.workdir, verbose=not args.quiet,
                            keep=args.keep, limit=args.limit,
                            use_mpi=False if args.serial else None,
                            fresh_instance=args.fresh_instance)
        if "total" not in info:          # a worker rank: the master prints
            return 0
    with ResultStore(args.db) as store:
        rows = store.rows(cfg.name)
        stats = group_stats(rows)
        for fmt in args.export:
            out = Path(args.db).with_suffix("." + fmt)
            (store.export_csv if fmt == "csv" else store.export_parquet)(out, cfg.name)
            print(f"campaign: wrote {out}", file=sys.stderr)
        nfail = len(store.failures())
    if args.json:
        json.dump({"run": info, "stats": stats}, sys.stdout, indent=1)
        sys.stdout.write("\n")
    else:
        if info:
            print(f"campaign {cfg.name}: {info['ran']} impacts run, {info['done_before']} "
                  f"already stored, {info['failed']} failed, of {info['total']}; "
                  f"{info['elapsed']:.1f} s on {info['ranks']} rank(s)")
        print(format_table(stats))
    if info.get("failed"):
        print(f"campaign: {info['failed']} impact(s) failed (table 'failures' of {args.db}, "
              f"{nfail} recorded in total); run again to retry them", file=sys.stderr)
        return 1
    return 0
