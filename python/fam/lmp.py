"""Start LAMMPS from Python with the FAM plugin found.

The PyPI ``lammps`` wheel links against MPICH's ``libmpi.so.12`` from the ``mpich`` wheel
and finds plugins through ``LAMMPS_PLUGIN_PATH``.  :func:`prepare_environment` makes both
work without an activated environment; :func:`new_lammps` returns a ready instance.
"""

from __future__ import annotations

import ctypes
import os
import sys
from pathlib import Path

PLUGIN_NAME = "famplugin.so"


def plugin_dir() -> str:
    """Folder holding ``famplugin.so`` in this environment (the ``lammps.plugins`` entry point).

    ``FAM_PLUGIN_DIR`` overrides it (used for the Open MPI route).
    """
    override = os.environ.get("FAM_PLUGIN_DIR")
    if override:
        return override
    return str(Path(sys.prefix) / "lib" / "fam-plugins")


def plugin_path() -> Path:
    """Full path of the FAM plugin file."""
    return Path(plugin_dir()) / PLUGIN_NAME


_prepared = False


def prepare_environment() -> None:
    """Put the FAM plugin on LAMMPS_PLUGIN_PATH and preload MPICH's libmpi (idempotent)."""
    global _prepared
    if _prepared:
        return
    pdir = plugin_dir()
    paths = [p for p in os.environ.get("LAMMPS_PLUGIN_PATH", "").split(":") if p]
    if pdir not in paths:
        os.environ["LAMMPS_PLUGIN_PATH"] = ":".join([pdir] + paths)
    libmpi = Path(sys.prefix) / "lib" / "libmpi.so.12"
    if libmpi.exists():
        # liblammps.so needs libmpi.so.12; loading it globally first satisfies the loader
        ctypes.CDLL(str(libmpi), mode=ctypes.RTLD_GLOBAL)
    _prepared = True


def new_lammps(args: list[str] | None = None, comm=None, quiet: bool = True,
               require=None):
    """Create a ``lammps.lammps`` instance with the FAM styles available.

    Parameters
    ----------
    args : list of str, optional
        Extra LAMMPS command-line arguments.
    comm : mpi4py communicator, optional
        Communicator for the instance (default: MPI_COMM_WORLD).
    quiet : bool
        Suppress the screen output and the log file.
    require : sequence of (category, name), optional
        Styles that must be registered (default: every FAM style, :data:`FAM_STYLES`).
    """
    prepare_environment()
    from lammps import lammps  # imported late: needs libmpi first

    cmdargs = list(args or [])
    if quiet:
        cmdargs = ["-screen", "none", "-log", "none", "-nocite"] + cmdargs
    lmp = lammps(cmdargs=cmdargs, comm=comm) if comm is not None else lammps(cmdargs=cmdargs)
    try:
        require_fam_styles(lmp, require)
    except RuntimeError:
        lmp.close()
        raise
    return lmp


def clear_all(lmp) -> None:
    """``clear`` and delete every variable: the state in which a deck's ``index`` settings
    take effect again (``clear`` keeps variables, and an index variable is never redefined,
    so a setting of the previous impact would win)."""
    lmp.command("clear")
    # one call for all of them (the per-call overhead of the Python module is most of the cost)
    lmp.commands_list([f"variable {name} delete" for name in lmp.available_ids("variable")])


FAM_STYLES = (("bond", "fam"), ("angle", "fam"), ("dihedral", "fam"), ("improper", "fam"),
              ("fix", "fam/topology"), ("fix", "fam/damping"), ("fix", "fam/settle"),
              ("command", "fam_check"), ("command", "fam_orient"), ("command", "fam_json"),
              ("command", "fam_outdir"))
"""Every (category, name) style the FAM plugin registers."""


def require_fam_styles(lmp, styles=None) -> None:
    """Raise RuntimeError unless every style of ``styles`` (default: all FAM styles) is
    registered in ``lmp``."""
    missing = [
        f"{cat} {name}"
        for cat, name in (FAM_STYLES if styles is None else styles)
        if not lmp.has_style(cat, name)
    ]
    if missing:
        raise RuntimeError(
            "FAM styles missing from LAMMPS (" + ", ".join(missing) + "): the plugin "
            f"{plugin_path()} was not loaded; run tools/bootstrap.sh"
        )


def lmp_binary() -> Path:
    """The real ``lmp`` executable of the lammps wheel (``.venv/bin/lmp`` is a Python shim)."""
    import importlib.util

    spec = importlib.util.find_spec("lammps")
    if spec is None or spec.origin is None:
        raise RuntimeError("the lammps Python package is not installed; run tools/bootstrap.sh")
    return Path(spec.origin).parent / "lmp"


def mpirun_binary() -> Path:
    """``mpirun`` of this environment (MPICH's hydra from the mpich wheel)."""
    return Path(sys.prefix) / "bin" / "mpirun"


def subprocess_env(extra: dict | None = None) -> dict:
    """Environment for running ``lmp`` or an MPI Python script as a child process."""
    env = dict(os.environ)
    pdir = plugin_dir()
    env["LAMMPS_PLUGIN_PATH"] = ":".join(
        [pdir] + [p for p in env.get("LAMMPS_PLUGIN_PATH", "").split(":") if p and p != pdir])
    libdir = str(Path(sys.prefix) / "lib")
    env["LD_LIBRARY_PATH"] = ":".join(
        [libdir] + [p for p in env.get("LD_LIBRARY_PATH", "").split(":") if p and p != libdir])
    env.setdefault("OMP_NUM_THREADS", "1")
    if extra:
        env.update(extra)
    return env
