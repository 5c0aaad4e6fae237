"""Bad input to every ``fam`` sub-command: one line naming the problem, no traceback.

Each case runs ``fam ...`` with a prepared bad file or option, and asserts a non-zero exit,
a message that names the problem, no Python traceback, and that no file outside the run's
own output folder changed (the user's folder with its inputs and the repository's
``inputs/`` are snapshotted before and compared after).  The cases run ``fam.cli.main``
in-process (an escaping exception fails the test as a traceback would); a sample of them
also runs as a child process within a timeout, as a user runs it.  Campaign configs and
results stores: tests/test_bad_input_campaign.py.
"""

from __future__ import annotations

import json
import shutil

import pytest

from conftest import ROOT, assert_clean_failure, run_fam, run_fam_in_process, snapshot


@pytest.fixture(scope="module")
def user_files(tmp_path_factory):
    """A user's folder with bad inputs (created once; every test checks it stays as it is)."""
    u = tmp_path_factory.mktemp("user")
    data = json.loads((ROOT / "inputs" / "fam_cases.json").read_text())
    del data["cases"]["3"]["d_p"]
    (u / "nodp.json").write_text(json.dumps(data))
    data = json.loads((ROOT / "inputs" / "fam_cases.json").read_text())
    data["cases"]["2"]["gamma_p"] = -1
    (u / "negative_gamma.json").write_text(json.dumps(data))
    (u / "bad.json").write_text('{"cases": {"1": \n')
    good = (ROOT / "inputs" / "aggregates" / "default.data").read_text()
    (u / "default.data").write_text(good)
    (u / "trunc.data").write_text(good[: len(good) // 3])
    (u / "garbage.data").write_text("this is not a LAMMPS data file\n")
    (u / "small.data").write_text(
        (ROOT / "inputs" / "campaigns" / "aggregates_n20" / "dp20_df2.2" / "agg_00.data")
        .read_text())
    (u / "dump.lammpstrj").write_text("ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n3\n")
    lines = good.splitlines(keepends=True)
    at = next(i for i, line in enumerate(lines) if line.startswith("Atoms")) + 2
    parts = lines[at].split()
    parts[3] = "nan"
    lines[at] = " ".join(parts) + "\n"
    (u / "nan.data").write_text("".join(lines))
    (u / "afolder").mkdir()
    return u


BAD = [
    # ---- fam params
    ("params-no-dp", ["params", "--file", "{u}/nodp.json", "--case", "1"],
     r"nodp\.json, case 3 lacks 'd_p'"),
    ("params-negative", ["params", "--file", "{u}/negative_gamma.json", "--case", "2"],
     r"case 2: 'gamma_p' must be a finite number > 0"),
    ("params-bad-json", ["params", "--file", "{u}/bad.json", "--case", "1"],
     r"bad\.json is not valid JSON"),
    ("params-missing-file", ["params", "--file", "{u}/nope.json", "--case", "1"],
     r"nope\.json not found"),
    ("params-unknown-case", ["params", "--case", "13"], r"unknown case '13'"),
    ("params-case-text", ["params", "--case", "ten"], r"unknown case 'ten'"),
    ("params-nothing", ["params"], r"give --case N"),
    ("params-wall", ["params", "--case", "1", "--wall", "B"], r"--wall: invalid choice"),
    ("params-decks-dir-file", ["params", "--write-decks", "--decks-dir", "{u}/bad.json"],
     r"--decks-dir .*bad\.json exists and is not a folder"),
    ("params-decks-dir-alone", ["params", "--case", "1", "--decks-dir", "{o}/d"],
     r"--decks-dir is the folder of --write-decks"),
    ("params-write-and-case", ["params", "--write-decks", "--case", "1", "--decks-dir", "{o}/d"],
     r"do not combine it with --case"),
    # ---- fam generate
    ("generate-n2", ["generate", "--n", "2", "--dp", "20", "--df", "2.2", "--seed", "1", "-o",
                     "{o}/a.data"], r"k_f = 2 works for n=2"),
    ("generate-df0.5", ["generate", "--dp", "20", "--df", "0.5", "--seed", "1", "-o",
                        "{o}/a.data"], r"no prefactor k_f works for n=40, D_f=0\.5"),
    ("generate-n3-kf", ["generate", "--n", "3", "--dp", "20", "--df", "1.1", "--kf", "1.3",
                        "--seed", "1", "-o", "{o}/a.data"], r"k_f = 1\.75\d* works"),
    ("generate-dp0", ["generate", "--dp", "0", "--df", "2.2", "--seed", "1", "-o", "{o}/a.data"],
     r"--dp: must be in \(0, inf\), got 0"),
    ("generate-dp-inf", ["generate", "--dp", "inf", "--df", "2.2", "--seed", "1", "-o",
                         "{o}/a.data"], r"--dp: must be finite"),
    ("generate-dp-nan", ["generate", "--dp", "nan", "--df", "2.2", "--seed", "1", "-o",
                         "{o}/a.data"], r"--dp: must be finite"),
    ("generate-df-above-3", ["generate", "--dp", "20", "--df", "3.5", "--seed", "1", "-o",
                             "{o}/a.data"], r"--df: must be in \(0, 3\]"),
    ("generate-n1", ["generate", "--n", "1", "--dp", "20", "--df", "2.2", "--seed", "1", "-o",
                     "{o}/a.data"], r"--n: must be in \[2, inf\)"),
    ("generate-n-float", ["generate", "--n", "4.5", "--dp", "20", "--df", "2.2", "--seed", "1",
                          "-o", "{o}/a.data"], r"--n: must be an integer"),
    ("generate-kf-negative", ["generate", "--dp", "20", "--df", "2.2", "--kf", "-1", "--seed",
                              "1", "-o", "{o}/a.data"], r"--kf: must be in \(0, inf\)"),
    ("generate-seed-negative", ["generate", "--dp", "20", "--df", "2.2", "--seed", "-3", "-o",
                                "{o}/a.data"], r"--seed: must be in \[0, inf\)"),
    ("generate-no-df", ["generate", "--dp", "20", "--seed", "1", "-o", "{o}/a.data"],
     r"method 'tunable' needs --df"),
    ("generate-output-folder", ["generate", "--dp", "20", "--df", "2.2", "--seed", "1", "-o",
                                "{u}/afolder"], r"afolder is a folder"),
    ("generate-order-unknown", ["generate", "--dp", "20", "--df", "2.2", "--seed", "1",
                                "--order", "hilbert", "-o", "{o}/a.data"],
     r"--order: invalid choice: 'hilbert'"),
    ("generate-output-no-parent", ["generate", "--dp", "20", "--df", "2.2", "--seed", "1", "-o",
                                   "{o}/no/such/a.data"],
     r"output folder .*no/such does not exist"),
    # ---- fam population
    ("population-unknown-case", ["population", "--case", "99", "--seed", "1", "-o", "{o}/p"],
     r"unknown case 99"),
    ("population-no-case", ["population", "--seed", "1", "-o", "{o}/p"],
     r"give --case N or both --df and --dp"),
    ("population-count0", ["population", "--case", "1", "--seed", "1", "--count", "0", "-o",
                           "{o}/p"], r"--count: must be in \[1, 100\]"),
    ("population-output-file", ["population", "--case", "1", "--seed", "1", "-o",
                                "{u}/bad.json"], r"bad\.json exists and is not a folder"),
    # ---- fam fractal
    ("fractal-missing", ["fractal", "{u}/nope.data"], r"nope\.data not found"),
    ("fractal-garbage", ["fractal", "{u}/garbage.data"], r"garbage\.data: no Atoms section"),
    ("fractal-truncated", ["fractal", "{u}/trunc.data"], r"trunc\.data: .*"),
    # ---- fam analyze
    ("analyze-truncated", ["analyze", "{u}/trunc.data"], r"trunc\.data: "),
    ("analyze-truncated-fam", ["analyze", "{u}/trunc.data", "--engine", "fam"], r"trunc\.data: "),
    ("analyze-garbage", ["analyze", "{u}/garbage.data"], r"garbage\.data: no Atoms section"),
    ("analyze-missing", ["analyze", "{u}/nope.data"], r"nope\.data not found"),
    ("analyze-nan", ["analyze", "{u}/nan.data", "--engine", "fam"],
     r"non-finite positions or velocities of 1 aggregate particle\(s\) \(atom IDs 1\)"),
    ("analyze-folder", ["analyze", "{u}/afolder"], r"afolder is a folder"),
    ("analyze-initial-truncated", ["analyze", "{u}/default.data", "--initial",
                                   "{u}/trunc.data"], r"trunc\.data: "),
    ("analyze-initial-other", ["analyze", "{u}/default.data", "--initial", "{u}/small.data"],
     r"initial and final states hold different aggregate particles"),
    ("analyze-sphere-term", ["analyze", "{u}/default.data", "--sphere-term", "-1"],
     r"--sphere-term: must be in \[0, inf\)"),
    ("analyze-wall-type", ["analyze", "{u}/default.data", "--wall-type", "0"],
     r"--wall-type: must be in \[1, inf\)"),
    ("analyze-engine", ["analyze", "{u}/default.data", "--engine", "ovito"],
     r"--engine: invalid choice"),
    # ---- fam render
    ("render-garbage", ["render", "aggregate", "{u}/garbage.data", "-o", "{o}/a.png"],
     r"garbage\.data: no Atoms section"),
    ("render-truncated-dump", ["render", "impact", "{u}/dump.lammpstrj", "-o", "{o}/a.png",
                               "--d-p", "20"], r"dump\.lammpstrj: malformed or truncated"),
    ("render-impact-no-dp", ["render", "impact", "{u}/dump.lammpstrj", "-o", "{o}/a.png"],
     r"needs --d-p"),
    ("render-frames0", ["render", "impact", "{u}/dump.lammpstrj", "-o", "{o}/a.png", "--d-p",
                        "20", "--frames", "0"], r"--frames: must be in \[1, 100\]"),
    ("render-output-no-parent", ["render", "aggregate", "{u}/default.data", "-o",
                                 "{o}/no/such/a.png"], r"give a PNG file name in an existing"),
    ("render-missing", ["render", "aggregate", "{u}/nope.data", "-o", "{o}/a.png"],
     r"nope\.data not found"),
    # ---- fam figures
    ("figures-missing-store", ["figures", "--db", "{u}/nope.sqlite", "-o", "{o}/f"],
     r"results store .*nope\.sqlite not found"),
    ("figures-garbage-store", ["figures", "--db", "{u}/bad.json", "-o", "{o}/f"],
     r"bad\.json is not a FAM results store"),
    ("figures-store-folder", ["figures", "--db", "{u}/afolder", "-o", "{o}/f"],
     r"afolder is a folder"),
    # ---- fam itself
    ("unknown-command", ["simulate"], r"invalid choice: 'simulate'"),
]


@pytest.mark.parametrize("argv,pattern", [b[1:] for b in BAD], ids=[b[0] for b in BAD])
def test_bad_command_input(user_files, tmp_path, monkeypatch, capsys, argv, pattern):
    out = tmp_path / "out"
    out.mkdir()
    monkeypatch.chdir(tmp_path)
    before = (snapshot(user_files), snapshot(ROOT / "inputs"))
    proc = run_fam_in_process([a.format(u=user_files, o=out) for a in argv], capsys)
    assert_clean_failure(proc, pattern)
    assert (snapshot(user_files), snapshot(ROOT / "inputs")) == before


# one case per sub-command as a child process (exit code, stderr, timeout as a user sees them)
AS_CHILD = ["params-no-dp", "generate-n2", "population-unknown-case", "fractal-garbage",
            "analyze-truncated", "render-truncated-dump", "figures-garbage-store"]


@pytest.mark.parametrize("name", AS_CHILD)
def test_bad_command_input_as_a_child_process(user_files, tmp_path, name):
    argv, pattern = {b[0]: b[1:] for b in BAD}[name]
    out = tmp_path / "out"
    out.mkdir()
    before = (snapshot(user_files), snapshot(ROOT / "inputs"))
    proc = run_fam([a.format(u=user_files, o=out) for a in argv], cwd=tmp_path, timeout=120)
    assert_clean_failure(proc, pattern)
    assert (snapshot(user_files), snapshot(ROOT / "inputs")) == before


def test_no_stray_files_beside_the_output(tmp_path, capsys):
    """A failed generate writes nothing, not even a partial data file."""
    out = tmp_path / "out"
    out.mkdir()
    proc = run_fam_in_process(["generate", "--n", "2", "--dp", "20", "--df", "2.2", "--seed", "1",
                        "-o", str(out / "a.data")], capsys)
    assert proc.returncode == 1
    assert list(out.iterdir()) == []
    shutil.rmtree(out)
