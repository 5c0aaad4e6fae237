"""Where a campaign's run time goes relative to each impact's last topology change (benchmark).

From a campaign store: per speed band, the share of the store's run time, and within it the
share spent after the impact's last bond event (``t_last_change`` of fix fam/settle), and
after that event plus one settled window.  The first is the ceiling of any earlier end of
impacts that keeps every topology event (an exact "nothing can change any more" test could
save at most this); the second what an end right after one window would save.

    python bench/time_after_change.py out/campaign.sqlite [more.sqlite ...]
"""

from __future__ import annotations

import argparse
import json
import sqlite3
from collections import defaultdict

BANDS = ((10.0, "U <= 10 m/s"), (30.0, "10 < U <= 30 m/s"), (float("inf"), "U > 30 m/s"))


def band(U: float) -> str:
    return next(name for top, name in BANDS if U <= top)


def shares(db: str) -> dict:
    """{band: [impacts, run s, run s after the last change, run s after it + one window,
    impacts ended by tmax]} (run time split in proportion to simulated time)."""
    out = defaultdict(lambda: [0, 0.0, 0.0, 0.0, 0])
    con = sqlite3.connect(f"file:{db}?mode=ro", uri=True)
    for U, run_time, obs in con.execute("select U, run_time, observables from impacts"):
        s = json.loads(obs)["summary"]
        after = s["t_after_contact"]
        last = s.get("t_last_change") or 0.0
        row = out[band(U)]
        row[0] += 1
        row[1] += run_time
        if after > 0:
            row[2] += run_time * max(0.0, after - last) / after
            row[3] += run_time * max(0.0, after - last - s["t_window"]) / after
        row[4] += not s["settled"]
    con.close()
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("stores", nargs="+")
    a = ap.parse_args()
    for db in a.stores:
        rows = shares(db)
        total = sum(r[1] for r in rows.values())
        print(f"{db}\n| speed band | impacts | share of run time | after the last change | "
              f"after it + one window | ended by tmax |\n|---|---|---|---|---|---|")
        for _, name in BANDS:
            if name in rows:
                n, t, t1, t2, tm = rows[name]
                print(f"| {name} | {n} | {t / total:.2f} | {t1 / t:.2f} | {t2 / t:.2f} | {tm} |")
        t1 = sum(r[2] for r in rows.values()) / total
        t2 = sum(r[3] for r in rows.values()) / total
        print(f"| all | {sum(r[0] for r in rows.values())} | 1.00 | {t1:.2f} | {t2:.2f} | "
              f"{sum(r[4] for r in rows.values())} |\n")


if __name__ == "__main__":
    main()
