"""FAM against the DEM-JKR model on the same impacts (benchmark tool, docs/validation.md).

Reads one or more result stores holding rows of both contact models (store column
``model``), pairs the two models per (case, U) and prints a Markdown table of the means and
standard deviations (spread of the impacts of a point) of zeta/zeta0, <R_g>/<R_g0> and the
fragment count, the mean Dominik-Tielens ratio E_kin/E_break of each model (fam.energy), and
the number of impacts.  Only impacts run with both models are used (paired by case, U,
aggregate and orientation seed).

    python bench/compare_models.py A.sqlite [B.sqlite ...] [--write SECTION --doc docs/validation.md]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from common import existing_section, md_table, write_section


def _rows(paths):
    from fam.campaign.store import ResultStore

    rows = []
    for p in paths:
        with ResultStore(p) as store:
            rows += store.rows()
    return rows


def table(rows) -> str:
    from fam.campaign.stats import group_stats
    from fam.energy import row_energy_ratio

    ident = {}
    for r in rows:
        ident.setdefault(r.get("model") or "fam", set()).add(
            (r["case_id"], r["U"], r["agg"], r["seed"]))
    both = set.intersection(*ident.values()) if ident else set()
    rows = [r for r in rows if (r["case_id"], r["U"], r["agg"], r["seed"]) in both]
    by_model = {}
    for r in rows:
        by_model.setdefault(r.get("model") or "fam", []).append(r)
    stats = {m: {(s["case"], s["U"]): s for s in group_stats(rs)} for m, rs in by_model.items()}
    ratio = {}
    for m, rs in by_model.items():
        for r in rs:
            ratio.setdefault((m, int(r["case_id"]), float(r["U"])), []).append(
                row_energy_ratio(r))
    keys = sorted(set().union(*[set(v) for v in stats.values()]))
    head = ["case", "U m/s", "n FAM / JKR", "zeta/zeta0 FAM", "zeta/zeta0 JKR",
            "Rg/Rg0 FAM", "Rg/Rg0 JKR", "fragments FAM", "fragments JKR",
            "E_kin/E_break FAM", "E_kin/E_break JKR"]
    out = []
    for k in keys:
        f, j = stats.get("fam", {}).get(k), stats.get("jkr", {}).get(k)

        def cell(s, name, fmt="{:.3f}"):
            return "" if s is None else f"{fmt.format(s[name])} ± {fmt.format(s[name + '_std'])}"

        def er(m):
            v = ratio.get((m, *k))
            return "" if not v else f"{np.mean(v):.3g}"

        out.append([k[0], f"{k[1]:g}", f"{f['n'] if f else 0} / {j['n'] if j else 0}",
                    cell(f, "zeta_ratio"), cell(j, "zeta_ratio"), cell(f, "rg_ratio"),
                    cell(j, "rg_ratio"), cell(f, "n_fragments", "{:.2f}"),
                    cell(j, "n_fragments", "{:.2f}"), er("fam"), er("jkr")])
    return md_table(head, out)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("stores", nargs="+")
    ap.add_argument("--write", help="also rewrite this section of --doc (new:NAME adds one)")
    ap.add_argument("--doc", type=Path, default=Path(__file__).resolve().parents[1] / "docs"
                    / "validation.md")
    args = ap.parse_args()
    if args.write:
        try:
            args.write = existing_section(args.doc)(args.write)
        except argparse.ArgumentTypeError as exc:
            ap.error(str(exc))
    text = table(_rows(args.stores))
    print(text)
    if args.write:
        write_section(args.write, text, args.doc)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
