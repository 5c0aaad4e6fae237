"""The Open MPI route: LAMMPS 4Feb2025 built from Debian's source package against
Open MPI, with the FAM plugin built from the same ``src/USER-FAM`` sources
(``tools/openmpi_route.sh``).

These tests compare the route with the main route (PyPI wheel + MPICH, ``.venv``): the same
energies and forces for the same configurations, the same topology events for the same short
impact, and on the route the same final bonds from ``mpirun -np 2`` as from one rank.  Both
environments are driven as child processes, so the file runs from either Python.

They are skipped unless the route is built: ``FAM_OPENMPI_ENV`` (the route's environment) or
the default ``${FAM_CACHE:-~/.cache/fam}/openmpi/env``.  Build it with
``bash tools/openmpi_route.sh``.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
from conftest import newer_sources

ROOT = Path(__file__).resolve().parents[1]


def _route_env_dir() -> Path:
    if os.environ.get("FAM_OPENMPI_ENV"):
        return Path(os.environ["FAM_OPENMPI_ENV"])
    cache = Path(os.environ.get("FAM_CACHE", Path.home() / ".cache" / "fam"))
    return cache / "openmpi" / "env"


ROUTE = _route_env_dir()
ROUTE_PY = ROUTE / "bin" / "python"
ROUTE_LMP = ROUTE / "bin" / "lmp"
ROUTE_MPIRUN = ROUTE / "bin" / "mpirun"
ROUTE_PLUGIN = ROUTE / "lib" / "fam-plugins" / "famplugin.so"
WHEEL = Path(os.environ.get("FAM_WHEEL_ENV", ROOT / ".venv"))
WHEEL_PY = WHEEL / "bin" / "python"
WHEEL_PLUGIN = WHEEL / "lib" / "fam-plugins" / "famplugin.so"

_missing = [str(p) for p in (ROUTE_PY, ROUTE_LMP, ROUTE_MPIRUN, ROUTE_PLUGIN) if not p.exists()]
# a route plugin older than these sources was built from other code (an earlier checkout):
# not built for this one
_stale = [] if _missing else newer_sources(ROUTE_PLUGIN)
if _stale:
    _missing = [f"{ROUTE_PLUGIN} built before {', '.join(_stale[:3])} changed"]
if _missing and os.environ.get("FAM_REQUIRE_ROUTE"):   # set by .ci/run after building it
    raise RuntimeError(f"FAM_REQUIRE_ROUTE is set but the Open MPI route is not built for "
                       f"these sources: {_missing}; run bash tools/openmpi_route.sh")
pytestmark = pytest.mark.skipif(
    bool(_missing),
    reason=f"Open MPI route not built for these sources ({'; '.join(_missing)}): run "
           "`bash tools/openmpi_route.sh` or set FAM_OPENMPI_ENV")
needs_wheel = pytest.mark.skipif(
    not (WHEEL_PY.exists() and WHEEL_PLUGIN.exists()),
    reason=f"main route not built ({WHEEL_PY}, {WHEEL_PLUGIN}): run `bash tools/bootstrap.sh`")
IMPACT = ROOT / "inputs" / "impact.in"
needs_impact = pytest.mark.skipif(not IMPACT.exists(), reason="inputs/impact.in not written yet")

MPI_FLAGS = ["--oversubscribe"] + (["--allow-run-as-root"] if os.geteuid() == 0 else [])


def _clean_paths(value: str, drop: Path) -> list[str]:
    return [p for p in value.split(":") if p and not p.startswith(str(drop))]


def route_env(extra: dict | None = None) -> dict:
    """Environment of the Open MPI route (what its bin/activate sets), for child processes."""
    env = {k: v for k, v in os.environ.items()
           if k not in ("PYTHONPATH", "PYTHONHOME", "FAM_PLUGIN_DIR", "VIRTUAL_ENV")}
    env["VIRTUAL_ENV"] = str(ROUTE)
    env["PATH"] = ":".join([str(ROUTE / "bin")] + _clean_paths(env.get("PATH", ""), WHEEL))
    env["LAMMPS_PLUGIN_PATH"] = str(ROUTE_PLUGIN.parent)
    env["FAM_PLUGIN_DIR"] = str(ROUTE_PLUGIN.parent)
    env["LD_LIBRARY_PATH"] = ":".join([str(ROUTE / "lib")]
                                      + _clean_paths(env.get("LD_LIBRARY_PATH", ""), WHEEL))
    env["OMP_NUM_THREADS"] = "1"
    if os.geteuid() == 0:  # Open MPI refuses root unless told
        env["OMPI_ALLOW_RUN_AS_ROOT"] = "1"
        env["OMPI_ALLOW_RUN_AS_ROOT_CONFIRM"] = "1"
    env["OMPI_MCA_rmaps_base_oversubscribe"] = "1"
    if extra:
        env.update(extra)
    return env


def wheel_env() -> dict:
    """Environment of the main route (.venv): the wheel's plugin, MPICH's libmpi."""
    env = {k: v for k, v in os.environ.items()
           if k not in ("PYTHONPATH", "PYTHONHOME", "FAM_PLUGIN_DIR", "VIRTUAL_ENV")
           and not k.startswith("OMPI_")}
    env["VIRTUAL_ENV"] = str(WHEEL)
    env["PATH"] = ":".join([str(WHEEL / "bin")] + _clean_paths(env.get("PATH", ""), ROUTE))
    env["LAMMPS_PLUGIN_PATH"] = str(WHEEL_PLUGIN.parent)
    env["LD_LIBRARY_PATH"] = ":".join([str(WHEEL / "lib")]
                                      + _clean_paths(env.get("LD_LIBRARY_PATH", ""), ROUTE))
    env["OMP_NUM_THREADS"] = "1"
    return env


def run(cmd, env, cwd=None, timeout=900, stdin=None) -> subprocess.CompletedProcess:
    cmd = [str(c) for c in cmd]
    proc = subprocess.run(cmd, env=env, cwd=cwd, capture_output=True, text=True,
                          timeout=timeout, input=stdin)
    if proc.returncode != 0:
        raise AssertionError(f"{' '.join(cmd)} failed ({proc.returncode}):\n"
                             f"{proc.stdout[-4000:]}\n{proc.stderr[-4000:]}")
    return proc


def route_mpirun(nprocs: int, argv: list, **kw) -> subprocess.CompletedProcess:
    return run([ROUTE_MPIRUN, "-np", str(nprocs)] + MPI_FLAGS + list(argv), route_env(), **kw)


# --------------------------------------------------------------------------- the build itself
def test_route_is_lammps_4feb2025_with_open_mpi():
    """lmp, liblammps and mpi4py of the route use Open MPI (not the wheel's MPICH)."""
    ldd = run(["ldd", ROUTE_LMP], route_env()).stdout
    assert re.search(r"libmpi\.so\.40 => \S*openmpi", ldd) or "libmpi.so.40" in ldd, ldd
    assert "libmpi.so.12" not in ldd, ldd
    assert re.search(r"liblammps\.so\S* => " + re.escape(str(ROUTE / "lib")), ldd), ldd
    code = textwrap.dedent("""
        import json
        from mpi4py import MPI
        import lammps
        lmp = lammps.lammps(cmdargs=["-screen", "none", "-log", "none", "-nocite"])
        print(json.dumps({"mpi": MPI.Get_library_version(), "version": lmp.version(),
                          "mpi_support": lmp.has_mpi_support,
                          "packages": lmp.installed_packages,
                          "module": lammps.__file__}))
        lmp.close()
    """)
    info = json.loads(run([ROUTE_PY, "-c", code], route_env()).stdout.strip().splitlines()[-1])
    assert "Open MPI" in info["mpi"], info["mpi"]
    assert info["version"] == 20250204, info["version"]
    assert info["mpi_support"]
    assert {"MOLECULE", "PLUGIN", "MC"} <= set(info["packages"]), info["packages"]
    assert info["module"].startswith(str(ROUTE)), info["module"]


def test_plugin_abi_matches_tree_header():
    """fam_lammpsplugin.h declares the same plugin interface as the tree's lammpsplugin.h."""
    tree = (ROUTE.parent / "src" / ".fam-tree")
    if not tree.exists():
        pytest.skip("route source tree record missing")
    header = Path(tree.read_text().strip()) / "src" / "lammpsplugin.h"
    check = ROUTE.parent / "plugin-abi-check" / "check.cpp"
    assert header.exists() and check.exists()
    src = check.read_text()
    # the check built by the route script must refer to this checkout's header
    src = re.sub(r'#include "[^"]*fam_lammpsplugin\.h"',
                 f'#include "{ROOT / "src" / "USER-FAM" / "fam_lammpsplugin.h"}"', src)
    assert str(header) in src
    cxx = shutil.which("g++") or shutil.which("c++")
    if cxx is None:
        pytest.skip("no C++ compiler")
    proc = subprocess.run([cxx, "-std=c++17", "-fsyntax-only", "-x", "c++", "-"], input=src,
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr


def test_tree_lmp_finds_plugin_through_plugin_path(tmp_path):
    """The tree's lmp loads famplugin.so from LAMMPS_PLUGIN_PATH with no extra flags."""
    proc = run([ROUTE_LMP, "-nocite", "-log", "none"], route_env(), cwd=tmp_path,
               stdin="plugin list\n")
    out = proc.stdout
    for style, name in (("bond", "fam"), ("angle", "fam"), ("dihedral", "fam"),
                        ("improper", "fam"), ("fix", "fam/topology"), ("fix", "fam/damping")):
        assert re.search(rf"{style} style plugin {re.escape(name)}\b", out), (style, name, out)
    # and without the plugin path the styles are absent (the test could fail)
    env = route_env({"LAMMPS_PLUGIN_PATH": str(tmp_path)})
    out2 = run([ROUTE_LMP, "-nocite", "-log", "none"], env, cwd=tmp_path,
               stdin="plugin list\n").stdout
    assert "bond style plugin fam" not in out2


def test_mpi4py_and_lammps_module_on_two_ranks():
    """The route's Python runs LAMMPS on 2 Open MPI ranks through mpi4py."""
    code = textwrap.dedent("""
        import sys
        sys.path.insert(0, %r)
        from mpi4py import MPI
        from fam import lmp as famlmp
        lmp = famlmp.new_lammps(comm=MPI.COMM_WORLD)
        n = lmp.extract_setting("world_size")
        r = lmp.extract_setting("world_rank")
        tot = MPI.COMM_WORLD.allreduce(1)
        rows = MPI.COMM_WORLD.gather((r, n, tot, MPI.COMM_WORLD.Get_rank()))
        if MPI.COMM_WORLD.Get_rank() == 0:
            print("ROWS", sorted(rows), flush=True)
        lmp.close()
    """) % str(ROOT / "python")
    out = route_mpirun(2, [ROUTE_PY, "-c", code]).stdout
    assert "ROWS [(0, 2, 2, 0), (1, 2, 2, 1)]" in out, out


# --------------------------------------------------------------------------- forces: both routes
PROBE = r'''
"""Energies and forces of the shared force cases (tests/forcecase.py) in one LAMMPS."""
import json, sys
sys.path[:0] = [sys.argv[1] + "/tests", sys.argv[1] + "/python"]
import numpy as np
import forcecase as fc
from fam import lmp as famlmp

comm = None
try:
    from mpi4py import MPI
    comm = MPI.COMM_WORLD
except ImportError:
    pass
nprocs = comm.Get_size() if comm is not None else 1
rank = comm.Get_rank() if comm is not None else 0
out_path, workdir, ncase = sys.argv[2], sys.argv[3], int(sys.argv[4])
cases = fc.random_cases(count=ncase) + fc.degenerate_cases()
FORCE_STYLES = [(c, "fam") for c in ("bond", "angle", "dihedral", "improper")]


def new_lammps(comm):
    try:  # only the four force styles are needed here
        return famlmp.new_lammps(comm=comm, require=FORCE_STYLES)
    except TypeError:  # fam.lmp without the require argument
        return famlmp.new_lammps(comm=comm)


result = []
for k, case in enumerate(cases):
    for cname in ("unitish", "realistic"):
        data = f"{workdir}/case{k}-{cname}.data"
        if rank == 0:
            case.write(data)
        if comm is not None:
            comm.Barrier()
        lmp = new_lammps(comm)
        procs = f"{nprocs} 1 1" if nprocs > 1 else None
        for cmd in fc.lammps_setup_commands(data, fc.COEFF_SETS[cname], processors=procs):
            lmp.command(cmd)
        lmp.command("run 0 post no")              # capture reference values at x0
        fc.scatter_positions(lmp, case.x1)
        lmp.command("run 0 post no")              # compare at x1
        e = fc.thermo_energies(lmp)
        f = fc.gather(lmp, "f")
        result.append({"case": case.name, "coeffs": cname, "energies": e, "f": f.tolist()})
        lmp.close()
if rank == 0:
    with open(out_path, "w") as fh:
        json.dump(result, fh)
'''

N_FORCE_CASES = 24


def _probe(tmp_path: Path, which: str, nprocs: int = 1) -> list:
    work = tmp_path / f"{which}-np{nprocs}"
    work.mkdir()
    probe = work / "probe.py"
    probe.write_text(PROBE)
    out = work / "out.json"
    args = [probe, ROOT, out, work, N_FORCE_CASES]
    if which == "wheel":
        run([WHEEL_PY] + args, wheel_env())
    elif nprocs == 1:
        run([ROUTE_PY] + args, route_env())
    else:
        route_mpirun(nprocs, [ROUTE_PY] + args)
    return json.loads(out.read_text())


def _compare_forces(a: list, b: list, rtol: float) -> None:
    assert len(a) == len(b) > 0
    nonzero = 0
    for ra, rb in zip(a, b):
        assert (ra["case"], ra["coeffs"]) == (rb["case"], rb["coeffs"])
        for key, ea in ra["energies"].items():
            eb = rb["energies"][key]
            assert np.isfinite(ea) and np.isfinite(eb)
            assert abs(ea - eb) <= rtol * max(abs(ea), abs(eb), 1e-12), (ra["case"], key, ea, eb)
        fa, fb = np.array(ra["f"]), np.array(rb["f"])
        assert fa.shape == fb.shape and np.isfinite(fa).all()
        scale = max(np.abs(fa).max(), 1e-12)
        assert np.abs(fa - fb).max() <= rtol * scale, (ra["case"], np.abs(fa - fb).max(), scale)
        nonzero += scale > 1e-8
    assert nonzero >= len(a) // 2  # the comparison is not between zeros


@needs_wheel
def test_same_energies_and_forces_on_both_routes(tmp_path):
    """Wheel+MPICH and tree+Open MPI (1 and 2 ranks) give the same energies and forces."""
    wheel = _probe(tmp_path, "wheel")
    route1 = _probe(tmp_path, "route", 1)
    _compare_forces(route1, wheel, rtol=1e-10)
    route2 = _probe(tmp_path, "route", 2)
    _compare_forces(route2, route1, rtol=1e-10)


# --------------------------------------------------------------------------- impacts
def _read_bonds(path: Path) -> set:
    """Bonds of a LAMMPS data file as a set of (type, min tag, max tag)."""
    bonds, section = set(), None
    for line in path.read_text().splitlines():
        s = line.split("#")[0].strip()
        if not s:
            continue
        if s[0].isalpha():  # a section header ("Atoms", "Bonds", "Bond Coeffs", ...)
            section = s
            continue
        if section == "Bonds":
            _, t, i, j = s.split()[:4]
            bonds.add((int(t), min(int(i), int(j)), max(int(i), int(j))))
    return bonds


def _impact(tmp_path: Path, which: str, nprocs: int, variables: dict) -> tuple[set, dict]:
    """Run inputs/impact.in (in a scratch folder); return (final bonds, summary.json)."""
    work = tmp_path / f"impact-{which}-np{nprocs}"
    work.mkdir()
    out = work / "out"
    argv = ["-in", IMPACT, "-nocite", "-log", work / "log.lammps",
            "-var", "fam_root", ROOT, "-var", "out", out]
    for k, v in variables.items():
        argv += ["-var", k, v]
    if which == "wheel":
        lmp = run([WHEEL_PY, "-c", "import sys; sys.path.insert(0, %r); from fam import lmp; "
                   "print(lmp.lmp_binary())" % str(ROOT / "python")], wheel_env()).stdout.strip()
        proc = run([lmp] + argv, wheel_env(), cwd=work)
    elif which == "builtin":  # FAM compiled in: no plugin may be loaded as well
        proc = run([ROUTE / "bin" / "lmp_fam"] + argv,
                   route_env({"LAMMPS_PLUGIN_PATH": str(work)}), cwd=work)
    elif nprocs == 1:
        proc = run([ROUTE_LMP] + argv, route_env(), cwd=work)
    else:
        proc = route_mpirun(nprocs, [ROUTE_LMP] + argv, cwd=work)
    final = out / "final.data"
    assert final.exists(), f"impact.in wrote no {final}; stdout tail:\n{proc.stdout[-3000:]}"
    if nprocs > 1:
        assert f"on {nprocs} procs" in proc.stdout, proc.stdout[-2000:]
    return _read_bonds(final), json.loads((out / "summary.json").read_text())


SHORT = {"U": "50", "tmax": os.environ.get("FAM_ROUTE_SHORT_TMAX", "0.5")}
"""A short impact of the bundled aggregate (case 10, 20 nm): ~0.8 ns, ~2000 steps, about 70
bonds broken and 40 formed."""


def _events(summary: dict) -> tuple:
    return tuple(summary[k] for k in ("bonds_broken", "bonds_formed", "bonds_final",
                                      "wall_bonds_final", "n_fragments", "steps"))


@needs_wheel
@needs_impact
def test_same_topology_events_on_both_routes(tmp_path):
    """The same short impact breaks and forms the same bonds on both routes."""
    wheel, sw = _impact(tmp_path, "wheel", 1, SHORT)
    route, sr = _impact(tmp_path, "route", 1, SHORT)
    assert sw["bonds_broken"] > 0 and sw["bonds_formed"] > 0, sw  # events happened
    assert _events(sr) == _events(sw), (sr, sw)
    assert route == wheel, sorted(route ^ wheel)[:20]


@needs_impact
def test_impact_two_ranks_same_final_bonds(tmp_path):
    """`mpirun -np 2 lmp -in inputs/impact.in -var U 50` gives the final bonds of one rank."""
    one, s1 = _impact(tmp_path, "route", 1, {"U": "50"})
    two, s2 = _impact(tmp_path, "route", 2, {"U": "50"})
    assert s1["bonds_broken"] > 0, s1
    assert two == one, (len(one), len(two), sorted(one ^ two)[:20])
    assert (s2["bonds_broken"], s2["bonds_formed"]) == (s1["bonds_broken"], s1["bonds_formed"])


@needs_impact
@pytest.mark.skipif(not (ROUTE / "bin" / "lmp_fam").exists(),
                    reason="lmp_fam (FAM compiled into LAMMPS) not built: FAM_BUILTIN=1 "
                           "bash tools/openmpi_route.sh")
def test_builtin_lmp_same_as_plugin(tmp_path):
    """lmp_fam (FAM compiled into the 4Feb2025 tree) runs the short impact like the plugin."""
    plug, sp = _impact(tmp_path, "route", 1, SHORT)
    built, sb = _impact(tmp_path, "builtin", 1, SHORT)
    assert sp["bonds_broken"] > 0, sp
    assert _events(sb) == _events(sp), (sb, sp)
    assert built == plug, sorted(built ^ plug)[:20]
