"""Are the observables of two campaign runs the same within statistical noise? (benchmark tool)

Compares two result stores of the same impacts (same cases, velocities, aggregates and
orientation seeds) run with different deck settings, e.g. the default time step against a
larger one (`"deck": {"omega_dt": 0.5}`).  Impacts are paired by (case, U, aggregate,
orientation seed).  Per (case, U) and pooled over all velocities of a case it reports, for
zeta/zeta_0, <R_g>/<R_g0>-style fragment R_g ratio, fragment count and the fragmented and
unchanged shares (and, outside "max abs z", the wall-bond and formed-bond counts): the mean
of each run, the mean paired difference and its standard error, and
z = difference / standard error (0 for differences below 1e-6 relative: round-off).
Chaotic impacts decorrelate individual outcomes, so the paired differences are noise of the
size of the outcome spread; a systematic effect shows as |z| well above 2 in the pooled
rows.  CPU time per impact is reported too.

    python bench/compare_paths.py A.sqlite B.sqlite [--label-a default --label-b fast]
    python bench/compare_paths.py A1.sqlite,A2.sqlite B1.sqlite,B2.sqlite   # several per side
    python bench/compare_paths.py A.sqlite B.sqlite --exclude 1,2,3@100 --compact
        # without cases 1-3 at U >= 100 m/s; only the differences, pooled per case
        [--write SECTION]      # also rewrite that section of docs/benchmarks.md
"""

from __future__ import annotations

import argparse
import math
from collections import defaultdict

from common import md_table, write_section, existing_section

OBS = (("zeta_ratio", "zeta/zeta0"), ("rg_ratio", "Rg/Rg0"), ("n_fragments", "fragments"),
       ("fragmented", "P(fragmented)"), ("unchanged", "P(unchanged)"))
#: reported beside the observables, not part of "max abs z": the aggregate-wall bond count
#: and the aggregate-aggregate bonds formed (late contacts of a creeping deposit change them)
EXTRA = (("n_wall_bonds", "wall bonds"), ("bonds_formed", "agg bonds formed"))


def _value(row: dict, key: str) -> float:
    if key in ("fragmented", "unchanged"):
        return 1.0 if row["regime"] == key else 0.0
    return float(row[key])


def _rows(paths: str) -> dict:
    """Rows of one side: one store, or several joined by commas (``a.sqlite,b.sqlite``)."""
    from fam.campaign.store import ResultStore

    out = {}
    for path in paths.split(","):
        try:
            with ResultStore(path, create=False) as store:
                rows = store.rows(variant=store.select_variant())     # the newest variant
        except ValueError as exc:
            if "written before versions" not in str(exc):
                raise
            rows = _unversioned_rows(path)
        for r in rows:
            key = (r["case_id"], float(r["U"]), r["agg_index"], r["seed"])
            if key in out:
                raise SystemExit(f"compare_paths: impact {key} is in two stores of {paths}")
            out[key] = r
    return out


def _unversioned_rows(path: str) -> list[dict]:
    """Rows of a store written before schema versions (e.g. by the code a change is compared
    against): its ``impacts`` table as it is, one campaign per store."""
    import sqlite3

    con = sqlite3.connect(f"file:{path}?mode=ro", uri=True)
    con.row_factory = sqlite3.Row
    try:
        return [dict(r) for r in con.execute("SELECT * FROM impacts")]
    finally:
        con.close()


def _stats(pairs: list[tuple[dict, dict]], key: str) -> tuple[float, float, float, float]:
    """(mean A, mean B, mean of B - A, standard error of that mean)."""
    a = [_value(x, key) for x, _ in pairs]
    b = [_value(y, key) for _, y in pairs]
    d = [y - x for x, y in zip(a, b)]
    n = len(d)
    md = sum(d) / n
    se = math.sqrt(sum((v - md) ** 2 for v in d) / (n - 1) / n) if n > 1 else float("nan")
    return sum(a) / n, sum(b) / n, md, se


def _resolution(ma: float, mb: float) -> float:
    """Mean differences below this are round-off, not effects (z = 0): trajectories that
    agree to 1e-6 relative (e.g. two builds of the same code) would otherwise give |z| of 1-2
    from differences of 1e-7 with standard errors of the same size."""
    return 1e-6 * max(1.0, abs(ma), abs(mb))


def _excluded(key: tuple, exclude: list[tuple[set, float]]) -> bool:
    return any(key[0] in cases and key[1] >= u_min for cases, u_min in exclude)


def parse_exclude(text: str) -> tuple[set, float]:
    """``1,2,3@100``: cases 1, 2, 3 at U >= 100 m/s."""
    try:
        cases, u_min = text.split("@")
        return {int(c) for c in cases.split(",")}, float(u_min)
    except ValueError:
        raise SystemExit(f"compare_paths: --exclude {text!r}: give CASES@U_MIN, e.g. 1,2,3@100")


def compare(path_a: str, path_b: str, exclude: list[tuple[set, float]] = ()
            ) -> tuple[list[list], list[list], dict]:
    ra, rb = _rows(path_a), _rows(path_b)
    common = sorted(k for k in set(ra) & set(rb) if not _excluded(k, exclude))
    if not common:
        raise SystemExit("compare_paths: the two stores share no impact (case, U, agg, seed)")
    groups: dict = defaultdict(list)
    for k in common:
        groups[(k[0], k[1])].append((ra[k], rb[k]))
        groups[(k[0], "all")].append((ra[k], rb[k]))
    rows, pooled = [], []
    cpu = {}
    for (case, U), pairs in sorted(groups.items(), key=lambda g: (g[0][0], math.inf
                                                                 if g[0][1] == "all"
                                                                 else g[0][1])):
        line = [case, U, len(pairs)]
        worst = 0.0
        for key, _name in OBS + EXTRA:
            ma, mb, md, se = _stats(pairs, key)
            z = md / se if se and se > 0 and abs(md) > _resolution(ma, mb) else 0.0
            if (key, _name) in OBS:
                worst = max(worst, abs(z))
            line += [f"{ma:.3f}", f"{mb:.3f}", f"{md:+.3f} ± {se:.3f}"]
        ta = sum(x["run_time"] for x, _ in pairs) / len(pairs)
        tb = sum(y["run_time"] for _, y in pairs) / len(pairs)
        line += [f"{worst:.1f}", f"{ta:.2f}", f"{tb:.2f}", f"{ta / tb:.2f}"]
        (pooled if U == "all" else rows).append(line)
        if U == "all":
            cpu[case] = (ta, tb)
    return rows, pooled, cpu


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("a")
    ap.add_argument("b")
    ap.add_argument("--label-a", default="A")
    ap.add_argument("--label-b", default="B")
    ap.add_argument("--write", type=existing_section(),
                    help="rewrite this section of docs/benchmarks.md (new:NAME adds one)")
    ap.add_argument("--intro", default="", help="text above the tables (with --write)")
    ap.add_argument("--exclude", action="append", default=[], metavar="CASES@U_MIN",
                    help="leave out these cases at U >= U_MIN, e.g. 1,2,3@100")
    ap.add_argument("--compact", action="store_true",
                    help="only the differences, pooled per case, and a per-velocity summary")
    args = ap.parse_args()
    rows, pooled, _ = compare(args.a, args.b, [parse_exclude(e) for e in args.exclude])
    head = ["case", "U m/s", "pairs"]
    for _key, name in OBS + EXTRA:
        head += [f"{name} {args.label_a}", f"{name} {args.label_b}", f"{name} diff ± se"]
    head += ["max abs z (observables)", f"s/impact {args.label_a}", f"s/impact {args.label_b}", "speed-up"]
    if args.compact:
        keep = [0, 2] + [k for k, h in enumerate(head) if h.endswith("diff ± se")] + \
            list(range(head.index("max abs z (observables)"), len(head)))
        zcol = head.index("max abs z (observables)")
        zs = sorted((float(r[zcol]), r[0], r[1]) for r in rows)
        n_over = sum(z > 2.0 for z, _, _ in zs)
        text = (args.intro + "\n\nPooled over the velocities of each case:\n\n"
                + md_table([head[k] for k in keep], [[r[k] for k in keep] for r in pooled])
                + f"\n\nPer velocity ({len(rows)} points): max abs z above 2 at {n_over}; "
                + "the largest: " + ", ".join(f"{z:.1f} (case {c}, {u:g} m/s)"
                                             for z, c, u in zs[::-1][:3]) + ".\n")
    else:
        text = (args.intro + "\n\nPooled over the velocities of each case:\n\n"
                + md_table(head, pooled) + "\n\nPer velocity:\n\n" + md_table(head, rows)
                + "\n")
    print(text)
    if args.write:
        write_section(args.write, text)


if __name__ == "__main__":
    main()
