"""Benchmark of the aggregate generators (not a test): prints wall-clock costs.

Usage (from the repository root, venv active)::

    python bench/bench_generate.py            # tunable 40 / 1000 / 10000, BD 40
    python bench/bench_generate.py --quick    # skips the 10 000-sphere aggregate
    python bench/bench_generate.py --bd-table # D_f vs control sphere (docs/aggregates.md)
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from fam.aggregate.bd import bd_aggregate, default_rcs
from fam.aggregate.datafile_build import aggregate_datafile
from fam.aggregate.fractal import df_pair_correlation, df_rg_growth_population
from fam.aggregate.tunable import tunable_aggregate
from fam.geometry import check_aggregate


def timed(fn, repeat=1):
    best, out = np.inf, None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t)
    return best, out


BD_TABLE = [("growing", r) for r in (5.0, 10.0, 20.0, 40.0, 80.0)] + \
           [("fixed", r) for r in (60.0, 80.0, 100.0, 150.0, 200.0, 300.0)]


def bd_table(count: int = 8, n: int = 40, d_p: float = 20.0) -> None:
    """Print D_f (R_g-N, pooled; pair correlation) vs the control sphere, seeds 0..count-1."""
    print("sphere   R_nm  D_f_rgn  k_f   D_f_pc  Rg_nm  OU_steps  s/aggregate")
    for sphere, rcs in BD_TABLE:
        t = time.perf_counter()
        res = [bd_aggregate(n, d_p, rcs, seed=s, sphere=sphere) for s in range(count)]
        dt = (time.perf_counter() - t) / count
        xs = [r.x for r in res]
        d_f, k_f = df_rg_growth_population(xs, d_p)
        pc = np.mean([df_pair_correlation(x, d_p) for x in xs])
        print(f"{sphere:8s} {rcs:5.0f}  {d_f:7.2f}  {k_f:4.2f}  {pc:6.2f}  "
              f"{np.mean([r.rg for r in res]):5.1f}  {np.mean([r.steps for r in res]):8.0f}  "
              f"{dt:6.1f}", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="skip N = 10 000")
    ap.add_argument("--bd-count", type=int, default=3, help="BD aggregates of 40 to time")
    ap.add_argument("--bd-table", action="store_true",
                    help="only the BD control-sphere table (several minutes)")
    args = ap.parse_args()
    if args.bd_table:
        bd_table()
        return
    d_p = 20.0
    print("method   N      D_f  k_f   seconds   notes")
    for d_f in (1.34, 1.8, 2.2):
        t, res = timed(lambda: tunable_aggregate(40, d_p, d_f, 1.3, seed=1), repeat=10)
        tw, _ = timed(lambda: aggregate_datafile(res.x, d_p, {}, topology=True), repeat=5)
        print(f"tunable  40     {d_f:<4} 1.3   {t:8.4f}  (+{tw:.4f} s data file w/ topology)")
    sizes = (1000,) if args.quick else (1000, 10000)
    for n in sizes:
        for d_f in (1.8, 2.2):
            t, res = timed(lambda: tunable_aggregate(n, d_p, d_f, 1.3, seed=1))
            check_aggregate(res.x, d_p)
            print(f"tunable  {n:<6} {d_f:<4} 1.3   {t:8.2f}  valid, R_g {res.rg:.1f} nm")
    rcs = default_rcs(40, d_p)
    ts, steps = [], []
    for s in range(args.bd_count):
        t, res = timed(lambda: bd_aggregate(40, d_p, rcs, seed=s))
        ts.append(t)
        steps.append(res.steps)
    print(f"bd       40     -    -     {np.mean(ts):8.2f}  mean of {args.bd_count}, growing "
          f"control sphere gap {rcs} nm, {np.mean(steps):.0f} OU steps of tau/100 per aggregate")


if __name__ == "__main__":
    main()
