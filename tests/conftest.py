"""Shared pytest fixtures for FAM for LAMMPS."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "python"))

from fam import lmp as famlmp  # noqa: E402


def newer_sources(plugin: Path) -> list[str]:
    """The plugin's sources (src/USER-FAM, CMakeLists.txt) changed after ``plugin`` was
    built: the tests would check the old code."""
    if not plugin.is_file():
        return []
    built = plugin.stat().st_mtime
    sources = [ROOT / "CMakeLists.txt", *sorted((ROOT / "src" / "USER-FAM").iterdir())]
    return [str(f.relative_to(ROOT)) for f in sources if f.is_file() and f.stat().st_mtime > built]


def pytest_configure(config) -> None:
    stale = newer_sources(famlmp.plugin_path())
    if stale:
        raise pytest.UsageError(
            f"the FAM plugin {famlmp.plugin_path()} is older than {', '.join(stale[:3])}"
            f"{' ...' if len(stale) > 3 else ''}: rebuild it first (bash tools/bootstrap.sh; "
            "for the Open MPI route bash tools/openmpi_route.sh)")


@pytest.fixture(scope="session")
def root() -> Path:
    return ROOT


@pytest.fixture
def new_lammps():
    """Factory for in-process LAMMPS instances with the FAM plugin; closed after the test."""
    made = []

    def factory(args=None, quiet=True):
        lmp = famlmp.new_lammps(args=args, quiet=quiet)
        made.append(lmp)
        return lmp

    yield factory
    for lmp in made:
        lmp.close()


def _run(cmd: list[str], cwd: Path | None, timeout: float, check: bool
         ) -> subprocess.CompletedProcess:
    """Run ``cmd`` in the LAMMPS environment; with ``check`` a non-zero exit fails the test."""
    proc = subprocess.run(cmd, cwd=cwd, env=famlmp.subprocess_env(), capture_output=True,
                          text=True, timeout=timeout)
    if check and proc.returncode != 0:
        raise AssertionError(f"{' '.join(cmd)} failed ({proc.returncode}):\n"
                             f"{proc.stdout[-4000:]}\n{proc.stderr[-4000:]}")
    return proc


def run_mpi(nprocs: int, argv: list[str], cwd: Path | None = None, timeout: float = 600,
            check: bool = True) -> subprocess.CompletedProcess:
    """Run ``argv`` under this environment's mpirun with ``nprocs`` ranks."""
    cmd = [str(famlmp.mpirun_binary()), "-np", str(nprocs)] + [str(a) for a in argv]
    return _run(cmd, cwd, timeout, check)


def run_lmp(input_file: Path | str, nprocs: int = 1, variables: dict | None = None,
            cwd: Path | None = None, timeout: float = 600, check: bool = True
            ) -> subprocess.CompletedProcess:
    """Run the wheel's lmp binary on ``input_file`` (with ``-var`` settings) on ``nprocs`` ranks."""
    argv = [str(famlmp.lmp_binary()), "-in", str(input_file), "-nocite"]
    for k, v in (variables or {}).items():
        argv += ["-var", str(k), str(v)]
    if nprocs == 1:
        return _run(argv, cwd, timeout, check)
    return run_mpi(nprocs, argv, cwd=cwd, timeout=timeout, check=check)


@pytest.fixture(scope="session")
def mpi():
    """Access to :func:`run_mpi` and :func:`run_lmp` for tests."""
    class _MPI:
        run = staticmethod(run_mpi)
        lmp = staticmethod(run_lmp)
        python = sys.executable
    return _MPI


@pytest.fixture(scope="session")
def fam_plugin():
    """The FAM plugin must load: tests that need it fail (never skip) when it does not."""
    try:
        famlmp.new_lammps().close()
    except Exception as exc:  # noqa: BLE001
        pytest.fail(f"FAM plugin not usable: {exc} (run tools/bootstrap.sh)")


needs_plugin = pytest.mark.usefixtures("fam_plugin")


def run_fam(argv: list, cwd: Path | None = None, timeout: float = 120, nprocs: int = 0,
            env: dict | None = None) -> subprocess.CompletedProcess:
    """Run ``fam ARGV`` as a child process (under ``mpirun -np NPROCS`` if ``nprocs``);
    never raises on a non-zero exit (the caller asserts)."""
    cmd = [sys.executable, "-m", "fam.cli", *[str(a) for a in argv]]
    if nprocs:
        cmd = [str(famlmp.mpirun_binary()), "-np", str(nprocs), *cmd]
    return subprocess.run(cmd, cwd=cwd, env=famlmp.subprocess_env(env), capture_output=True,
                          text=True, timeout=timeout)


def snapshot(folder: Path) -> dict:
    """{relative path: SHA-256} of every file under ``folder`` (to prove a run left them)."""
    import hashlib

    folder = Path(folder)
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}


def assert_clean_failure(proc: subprocess.CompletedProcess, pattern: str) -> None:
    """A bad input's run: non-zero exit, a message matching ``pattern`` (regex) on stderr,
    no Python traceback."""
    import re

    err = proc.stderr + proc.stdout
    assert proc.returncode != 0, f"exit 0 for a bad input:\n{err[-2000:]}"
    assert "Traceback" not in err, err[-3000:]
    assert re.search(pattern, err), f"no message matching {pattern!r} in:\n{err[-2000:]}"


def run_fam_in_process(argv: list, capsys) -> subprocess.CompletedProcess:
    """``fam.cli.main(ARGV)`` in this process, as a CompletedProcess (argparse's exits
    become return codes; an escaping exception fails the test, as a traceback would)."""
    from fam.cli import main

    try:
        rc = main([str(a) for a in argv])
    except SystemExit as exc:
        rc = exc.code
    cap = capsys.readouterr()
    return subprocess.CompletedProcess(argv, rc, cap.out, cap.err)
