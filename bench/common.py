"""Shared helpers of the FAM benchmarks (bench/*.py): machine description, aggregate cache,
LAMMPS timing-breakdown parsing, markdown output.  Benchmarks report numbers; they are not
timed tests."""

from __future__ import annotations

import argparse
import os
import platform
import re
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "benchmarks.md"
CACHE = Path(os.environ.get("FAM_BENCH_CACHE", "/tmp/fam-bench-cache"))

sys.path.insert(0, str(ROOT / "python"))


def machine() -> str:
    """One-line machine description: nproc, CPU model, load, LAMMPS/python versions."""
    model = "?"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    load = " ".join(f"{x:.1f}" for x in os.getloadavg())
    return (f"nproc={os.cpu_count()}, CPU {model}, load average {load} (1/5/15 min), "
            f"{platform.system()} {platform.release()}, Python {platform.python_version()}, "
            f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}")


def aggregate(n: int, d_p: float = 20.0, df: float = 2.2, seed: int = 1) -> Path:
    """Path of a cached `fam generate --topology` aggregate of n particles (made if absent)."""
    CACHE.mkdir(parents=True, exist_ok=True)
    from fam.aggregate.datafile_build import ZORDER_MIN

    # the atom order is part of the name: files from before Z-order are not reused
    order = "_zorder" if n >= ZORDER_MIN else ""
    f = CACHE / f"agg_n{n}_dp{d_p:g}_df{df:g}_s{seed}{order}.data"
    if not f.is_file():
        tmp = f.with_suffix(".tmp")
        t = time.perf_counter()
        subprocess.run(["fam", "generate", "--n", str(n), "--dp", f"{d_p:g}", "--df", f"{df:g}",
                        "--seed", str(seed), "--topology", "-o", str(tmp)], check=True)
        tmp.rename(f)
        print(f"# generated {f.name} in {time.perf_counter() - t:.1f} s", file=sys.stderr)
    return f


_SECTION = re.compile(r"^(Pair|Bond|Neigh|Comm|Output|Modify|Other)\s*\|\s*([0-9.eE+-]+)")
_LOOP = re.compile(r"^Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms")


def timing_blocks(log: str | Path) -> list[dict]:
    """Every run's timing breakdown of a LAMMPS log: [{'loop': s, 'steps': n, 'atoms': n,
    'Pair': avg s, 'Bond': ..., ..., 'cpu_frac': CPU use / wall}], in order (the 'avg time'
    column of every section)."""
    out, cur = [], None
    for line in Path(log).read_text(errors="replace").splitlines():
        m = _LOOP.match(line)
        if m:
            cur = {"loop": float(m[1]), "procs": int(m[2]), "steps": int(m[3]),
                   "atoms": int(m[4])}
            out.append(cur)
            continue
        if cur is not None and "% CPU use" in line:
            try:
                cur["cpu_frac"] = float(line.split("%")[0]) / 100.0
            except ValueError:
                pass
            continue
        if cur is not None:
            parts = [p.strip() for p in line.split("|")]
            if len(parts) >= 3 and parts[0] in ("Pair", "Bond", "Neigh", "Comm", "Output",
                                                 "Modify", "Other"):
                try:
                    cur[parts[0]] = float(parts[2])   # avg time column
                except ValueError:
                    pass
    return out


def md_table(header: list[str], rows: list[list]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for r in rows:
        lines.append("| " + " | ".join(str(c) for c in r) + " |")
    return "\n".join(lines)


def sections(doc: Path = DOC) -> list[str]:
    """Names of the blocks <!-- BEGIN name --> ... <!-- END name --> of ``doc``."""
    text = doc.read_text() if doc.is_file() else ""
    return [line.split("BEGIN", 1)[1].split("-->")[0].strip()
            for line in text.splitlines() if line.startswith("<!-- BEGIN ")]


def existing_section(doc: Path = DOC):
    """argparse type of a user-given section name: one that ``doc`` has, or a name prefixed
    with ``new:`` (a typo would otherwise append a stray section to the document)."""
    def check(name: str) -> str:
        if name.startswith("new:"):
            return name[4:]
        if name not in sections(doc):
            raise argparse.ArgumentTypeError(
                f"{doc.name} has no section '{name}' (it has: {', '.join(sections(doc))}); "
                f"write 'new:{name}' to add one")
        return name
    return check


def write_section(name: str, text: str, doc: Path = DOC) -> None:
    """Replace (or append) the block between <!-- BEGIN name --> and <!-- END name -->."""
    begin, end = f"<!-- BEGIN {name} -->", f"<!-- END {name} -->"
    block = f"{begin}\n{text.rstrip()}\n{end}"
    old = doc.read_text() if doc.is_file() else "# Benchmarks\n"
    if begin in old and end in old:
        pre = old.split(begin)[0]
        post = old.split(end, 1)[1]
        new = pre + block + post
    else:
        new = old.rstrip() + "\n\n" + block + "\n"
    doc.write_text(new)
    print(f"# wrote section '{name}' of {doc}", file=sys.stderr)
