"""inputs/impact.in against the typed settings table (python/fam/deck_settings.py), and the
deck's safety: bad settings stop early with a message naming them, output folders with
spaces stay in one piece and nothing outside ``out`` changes, a particle that tunnels through
the wall stops the run, the summary's fragment count is the bond-graph count.

The table is the one home of the settings; these tests check that the deck agrees with it
(names and defaults of its index variables, its ``fam_check`` lines) and that every value
the table refuses is also refused by LAMMPS running the deck.
"""

from __future__ import annotations

import hashlib
import json
import re
from pathlib import Path

import pytest

from conftest import ROOT, run_lmp
from fam import deck_settings as DS

DECK = ROOT / "inputs" / "impact.in"
TEXT = DECK.read_text()
DOC = ROOT / "docs" / "impact.md"
needs_plugin = pytest.mark.usefixtures("fam_plugin")

#: settings the deck passes straight to a style, fix or command that checks them
CHECKED_BY_STYLES = {"case": "include", "agg": "read_data", "seed": "fam_orient",
                     "mts": "angle_style fam every", "mts_ubdamp": "fix fam/damping ubevery",
                     "window": "fix fam/settle window", "vrest": "fix fam/settle vrest",
                     "etol": "fix fam/settle etol", "ufloor": "fix fam/settle ufloor",
                     "tmin": "fix fam/settle tmin", "separated": "fix fam/settle separated",
                     "fam_root": "include",
                     "out": "fam_outdir"}
#: the same for the DEM-JKR deck (its settings table: DS.JKR_SETTINGS)
JKR_CHECKED_BY_COMMANDS = {"case": "include", "agg": "read_data", "seed": "fam_orient",
                           "fam_root": "include", "out": "fam_outdir"}
#: model -> (deck text, settings checked by the commands they are passed to)
DECKS = {"fam": (TEXT, CHECKED_BY_STYLES),
         "jkr": ((ROOT / "inputs" / "impact_jkr.in").read_text(), JKR_CHECKED_BY_COMMANDS)}


def deck_variables(model: str = "fam") -> dict[str, str]:
    return dict(re.findall(r"^variable\s+(\S+)\s+index\s+(\S+)", DECKS[model][0],
                           flags=re.M))


def deck_checks(model: str = "fam") -> dict[str, list[str]]:
    """name -> the condition words of the deck's top-level ``fam_check name ${name} ...``."""
    out = {}
    for name, conds in re.findall(r"^fam_check (\w+) \$\{\1\} (.*)$", DECKS[model][0],
                                  flags=re.M):
        conds = re.sub(r'\s+hint\s+".*"$', "", conds)
        out[name] = conds.split()
    return out


def fam_check_accepts(conds: list[str], value: str) -> bool:
    """Python model of the fam_check command's conditions (docs/styles/fam_check.md)."""
    try:
        x = float(value)
        numeric = x == x and abs(x) != float("inf")
    except ValueError:
        numeric, x = False, 0.0
    ok, i = True, 0
    while i < len(conds):
        c = conds[i]
        if c == "int":
            ok &= numeric and x == int(x)
            i += 1
        elif c in (">", ">=", "<", "<="):
            b = float(conds[i + 1])
            ok &= numeric and {">": x > b, ">=": x >= b, "<": x < b, "<=": x <= b}[c]
            i += 2
        elif c == "in":
            ok &= value in conds[i + 1:]
            break
        else:
            raise AssertionError(f"unknown condition {c}")
    return ok


def table_accepts(s: DS.Setting, value: str) -> bool:
    try:
        s.check(value)
        return True
    except ValueError:
        return False


def probes(s: DS.Setting) -> list[str]:
    """Values around the allowed range of ``s`` (both sides of every bound)."""
    if s.kind == "choice":
        return list(s.choices) + ["nonsense", ""]
    vals = {s.default, "2.5", "-1", "0", "1", "abc", "1e6"}
    for b in (s.lo, s.hi):
        if b is not None:
            vals |= {f"{b:g}", f"{b - 0.5:g}", f"{b + 0.5:g}", f"{b - 1:g}", f"{b + 1:g}"}
    return sorted(v for v in vals if v)


def bad_values(s: DS.Setting) -> list[str]:
    return [v for v in probes(s) if v and not table_accepts(s, v)]


# ---------------------------------------------------------------- the deck and the table
@pytest.mark.parametrize("model", sorted(DECKS))
def test_deck_settings_are_the_table(model):
    """Every index variable of the deck is a setting of the table with the table's default,
    and every setting of the table is an index variable of the deck."""
    deck, table = deck_variables(model), DS.BY_MODEL[model]
    assert set(deck) == set(table), set(deck) ^ set(table)
    for name, default in deck.items():
        want = table[name].default
        assert default.replace("${fam_root}/", "") == want, (name, default, want)


@pytest.mark.parametrize("model", sorted(DECKS))
def test_every_setting_is_checked_once(model):
    """A setting is checked by a fam_check line or by the style it is passed to, never both
    and never neither."""
    checks = deck_checks(model)
    for name in DS.BY_MODEL[model]:
        by_deck, by_style = name in checks, name in DECKS[model][1]
        assert by_deck != by_style, (model, name, by_deck, by_style)


@pytest.mark.parametrize("model, name", [(m, n) for m in sorted(DECKS)
                                         for n in sorted(deck_checks(m))])
def test_fam_check_lines_agree_with_the_table(model, name):
    """The deck's fam_check conditions accept exactly the values the table accepts."""
    conds = deck_checks(model)[name]
    s = DS.BY_MODEL[model][name]
    for v in probes(s):
        assert fam_check_accepts(conds, v) == table_accepts(s, v), (name, v, conds)


@pytest.mark.parametrize("model, doc", [("fam", DOC), ("jkr", ROOT / "docs" / "validation.md")])
def test_docs_table_is_generated_from_the_table(model, doc):
    """The settings tables of docs/impact.md and docs/validation.md are the output of
    ``fam params --settings-table [--model jkr]``."""
    assert DS.markdown_table(model) in doc.read_text()


@pytest.mark.parametrize("model", sorted(DECKS))
def test_settings_table_command_prints_the_table(model):
    import subprocess
    import sys
    fam = Path(sys.executable).parent / "fam"
    proc = subprocess.run([str(fam), "params", "--settings-table", "--model", model],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout == DS.markdown_table(model)


# ---------------------------------------------------------------- bad settings in LAMMPS
def snapshot(folder: Path) -> dict[str, str]:
    """Content hashes of the files under ``folder`` (LAMMPS's own log.lammps excluded)."""
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file() and p.name != "log.lammps"}


@pytest.fixture
def guarded(tmp_path):
    """A working folder with files a careless deck could overwrite or delete."""
    cwd = tmp_path / "cwd"
    cwd.mkdir()
    for name in ("final.data", "initial.data", "summary.json", "dump.lammpstrj", "with",
                 "space"):
        (cwd / name).write_text(f"user file {name}\n")
    (cwd / "out").mkdir()
    (cwd / "out" / "keep.txt").write_text("user file\n")
    return cwd


BAD = [(s.name, v) for s in DS.SETTINGS if s.kind not in ("path", "text")
       for v in bad_values(s)[:3]]


@needs_plugin
@pytest.mark.parametrize("name,value", BAD)
def test_every_bad_setting_stops_early_naming_it(guarded, name, value):
    """Each value the table refuses stops LAMMPS before anything is written, with an error
    whose text or echoed input line names the setting; no file outside ``out`` changes."""
    before = snapshot(guarded)
    out = guarded / "out" / "run"
    proc = run_lmp(DECK, variables={"fam_root": ROOT, "out": out, "tmax": 0.1, name: value},
                   cwd=guarded, timeout=300, check=False)
    text = proc.stdout + proc.stderr
    assert proc.returncode != 0, text[-2000:]
    error = "\n".join(line for line in text.splitlines()
                      if line.startswith(("ERROR", "Last input line")))
    assert error, text[-2000:]
    assert name in error, error
    assert "Traceback" not in text
    assert not out.exists()
    assert snapshot(guarded) == before


# ---------------------------------------------------------------- outputs and guards
@needs_plugin
def test_output_folder_with_spaces_stays_in_one_piece(guarded):
    before = snapshot(guarded)
    out = guarded / "out" / "with space" / "a b"
    (out).mkdir(parents=True)
    (out / "summary.json").write_text("stale\n")       # an earlier run's output: replaced
    (out / "notes.txt").write_text("user file\n")      # not an output: kept
    run_lmp(DECK, variables={"fam_root": ROOT, "out": out, "U": 50, "tmax": 0.2, "dump": 1},
            cwd=guarded, timeout=600)
    for f in ("initial.data", "final.data", "summary.json", "dump.lammpstrj"):
        assert (out / f).is_file(), f
    assert json.loads((out / "summary.json").read_text())["U"] == 50
    assert (out / "notes.txt").read_text() == "user file\n"
    after = snapshot(guarded)
    for k in before:
        assert after[k] == before[k], k
    assert set(after) - set(before) == {str((out / f).relative_to(guarded)) for f in
                                        ("initial.data", "final.data", "summary.json",
                                         "dump.lammpstrj", "bonds.dump", "events.txt")} | {
        str((out / "notes.txt").relative_to(guarded))}


@needs_plugin
def test_tunnelling_through_the_wall_stops_with_the_cause(guarded):
    """-var U 1e5: the aggregate passes through the wall in a step; a guard stops the run
    with an error naming the cause, instead of a result."""
    out = guarded / "out" / "fast"
    proc = run_lmp(DECK, variables={"fam_root": ROOT, "out": out, "U": "1e5"}, cwd=guarded,
                   timeout=600, check=False)
    assert proc.returncode != 0
    # the first guard to see it names the cause: fix fam/topology (a contact found deep
    # inside r0: the impact too fast for the step) or fix fam/settle (through the wall)
    assert (("passed through the wall" in proc.stdout and "tunnelling" in proc.stdout)
            or "impact too fast for the step" in proc.stdout)
    assert not (out / "summary.json").exists()


def test_no_jump_and_one_dynamics_run():
    decks = list((ROOT / "inputs").glob("*.in"))
    assert all("jump" not in re.sub(r"#.*", "", d.read_text()) for d in decks)
    runs = re.findall(r"^run\s+(.*)$", TEXT, flags=re.M)
    assert [r for r in runs if not r.startswith("0")] and len(
        [r for r in runs if not r.startswith("0")]) == 1, runs
    assert len(TEXT.splitlines()) <= 200
    assert "lost ignore" not in TEXT
    assert not (ROOT / "inputs" / "impact_loop.in").exists()
