"""One impact in-process: the lammps Python module runs ``inputs/impact.in``.

:class:`ImpactRunner` keeps one LAMMPS instance for many impacts (``clear`` between them,
no per-impact start-up).  Per impact it

1. clears the instance and deletes every variable (``clear`` keeps variables, and an
   ``index`` variable cannot be redefined, so a stale value would leak into the next impact);
   this is the only reset: the previous impact's system stays in the instance until it;
2. sets the deck variables with ``variable NAME index VALUE``: the task's (U, case, agg,
   seed, angle and the campaign's deck overrides), ``out`` (a scratch folder per task),
   ``fam_root`` and ``write_files 0`` (1 with ``keep``), so the deck writes no data files;
3. runs ``file inputs/impact.in`` from the repository root;
4. analyses in-process, without data files: the final state gathered from the instance
   (:func:`fam.analysis.state_from_lammps`), the initial state from what the deck keeps in
   the instance (fix ``fam_x0``: the aggregate's positions when the initial state is fixed,
   variable ``fam_box0``: the box) with the bonds of the aggregate file (cached per file),
   plus ``f_topo[1]``/``f_topo[2]`` (cumulative bonds broken and formed, aggregate-wall bonds
   included) and the deck's ``${out}/summary.json``; the scratch folder is removed unless
   ``keep``.  A user deck without ``fam_x0``/``fam_box0`` (or one that leaves no system)
   falls back to ``${out}/initial.data`` and ``${out}/final.data``.

Tasks of kind ``collision`` run ``inputs/collision.in`` instead and are analysed by
:func:`fam.campaign.collision.observables` (two aggregates, no wall).

The returned row is deterministic for a given task: it does not depend on which instance or
rank ran it, nor on what that instance ran before.
"""

from __future__ import annotations

import functools
import json
import os
import shutil
import socket
import time
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from fam import observables
from fam.analysis import State, analyze_state, state_from_datafile, state_from_lammps
from fam.datafile import read_data
from fam.campaign import collision
from fam.campaign.config import ROOT, Task
from fam.energy import impact_energy
from fam.jkr import initial_contacts

#: the impact deck; ``FAM_IMPACT_DECK`` overrides it (a user's own deck with the same contract)
DECK = Path(os.environ.get("FAM_IMPACT_DECK") or ROOT / "inputs" / "impact.in")
#: the deck of a task with ``model`` jkr (the standard DEM-JKR model, docs/validation.md)
JKR_DECK = ROOT / "inputs" / "impact_jkr.in"


@contextmanager
def _cwd(path: Path):
    old = os.getcwd()
    os.chdir(path)
    try:
        yield
    finally:
        os.chdir(old)


@functools.lru_cache(maxsize=1)
def fam_version() -> str:
    """The installed fam package's version (looked up once per process)."""
    try:
        from importlib.metadata import version

        return version("fam")
    except Exception:  # noqa: BLE001
        return "unknown"


class ImpactRunner:
    """Run impacts one after another in one in-process LAMMPS instance.

    Parameters
    ----------
    workdir : str or Path
        Scratch folder; impact ``key`` writes into ``workdir/key`` (removed after analysis
        unless ``keep``).
    comm : mpi4py communicator, optional
        Communicator of the LAMMPS instance (MPI.COMM_SELF for campaign workers).
    deck : str or Path
        The impact deck (default ``inputs/impact.in``).
    keep : bool
        Keep each impact's output folder (initial/final data, summary).
    rank : int
        Recorded in the row (informational).
    fresh_instance : bool
        Create a new LAMMPS instance (in-process, a few ms) for every impact instead of
        ``clear``.  ``clear`` keeps LAMMPS's ``Variable`` object, whose ``random()`` generator
        of equal-style variables is seeded at its first use only; a deck drawing random numbers
        that way would make an impact depend on the impacts before it.  The project deck does
        not (tests/test_campaign.py checks history independence), so the default is ``clear``.
    """

    def __init__(self, workdir: str | Path, comm=None, deck: str | Path | None = None,
                 keep: bool = False, rank: int = 0, fresh_instance: bool = False):
        self.workdir = Path(workdir).resolve()
        self.workdir.mkdir(parents=True, exist_ok=True)
        self.comm = comm
        self.deck = Path(deck if deck is not None else DECK).resolve()
        self.fresh_instance = fresh_instance
        if not self.deck.is_file():
            raise FileNotFoundError(f"impact deck {self.deck} not found")
        self.keep = keep
        self.rank = rank
        self.host = socket.gethostname()
        self.lmp = None
        self._bonds_cache: dict = {}
        self._deck_hashes: dict[Path, str] = {}

    def _instance(self):
        if self.lmp is None:
            from fam.lmp import new_lammps

            self.lmp = new_lammps(comm=self.comm)
        return self.lmp

    def close(self) -> None:
        if self.lmp is not None:
            self.lmp.close()
            self.lmp = None

    def _reset(self, lmp) -> None:
        from fam.lmp import clear_all

        clear_all(lmp)

    def run(self, task: Task) -> dict:
        """Run ``task`` and return its store row (see :mod:`fam.campaign.store`).

        Raises
        ------
        RuntimeError
            If LAMMPS fails (the instance is discarded and recreated on the next call).
        """
        out = self.workdir / task.key
        if out.exists():
            shutil.rmtree(out)                 # a killed earlier attempt
        out.mkdir(parents=True)
        if self.fresh_instance:
            self.close()
        lmp = self._instance()
        t0 = time.perf_counter()
        try:
            self._reset(lmp)
            variables = task.variables()
            variables.update({"out": str(out), "fam_root": str(ROOT)})
            # the states are read from LAMMPS (and initial.data/final.data only by user decks
            # without fam_x0, which ignore the variable): no data files unless they are kept
            variables.setdefault("write_files", "1" if self.keep else "0")
            lmp.commands_list([f'variable {name} index "{value}"'
                               for name, value in variables.items()])
            deck = (collision.DECK if task.kind == "collision"
                    else self.deck if task.model == "fam" else JKR_DECK)
            self._check_deck_unchanged(Path(deck))
            with _cwd(ROOT):
                lmp.file(str(deck))
            run_time = time.perf_counter() - t0
            topo = self._fix_topo(lmp)
            if lmp.get_natoms() > 0:
                final = state_from_lammps(lmp)
            else:
                final = state_from_datafile(out / "final.data", "fam")
            # no second reset here: the reset at the start of the next impact clears this one
            # (one clear per impact instead of two; the instance keeps the last system until then)
        except Exception as exc:
            self.close()
            raise RuntimeError(f"impact {task.key} failed: {exc}") from exc
        initial = None
        if task.kind == "collision":        # two aggregates, no wall
            obs = collision.observables(self, lmp, task, out, final)
        else:
            initial = self._initial_state(lmp, task, out, final)
            obs = analyze_state(final, initial)
        summary_file = out / "summary.json"
        if summary_file.is_file() and "summary" not in obs:
            try:
                obs["summary"] = json.loads(summary_file.read_text())
            except json.JSONDecodeError:
                obs["summary"] = None
        if (initial is not None and isinstance(obs.get("summary"), dict)
                and "energy_ratio" not in obs["summary"]):
            e = impact_energy(task.model, task.case, obs["n_particles"],   # FAM deck: E_break
                              len(initial.aggregate()[3]), task.U)         # from the params
            obs["summary"].update(e_break=e["e_break"] * 1e21, energy_ratio=e["energy_ratio"])
        if not self.keep:
            shutil.rmtree(out, ignore_errors=True)
        return self._row(task, obs, topo, run_time)

    def _check_deck_unchanged(self, deck: Path) -> None:
        """Refuse to run a deck whose content changed since this runner's first impact with
        it: LAMMPS reads the file line by line, so an edit during a run can mix two versions
        in one impact, and rows would not come from the deck the store's provenance names."""
        from fam.campaign.provenance import sha256_file

        digest = sha256_file(deck)
        first = self._deck_hashes.setdefault(deck, digest)
        if digest != first:
            raise RuntimeError(f"the deck {deck} changed during the campaign; its rows would "
                               "not match the store's provenance: stop, then run the changed "
                               "deck as a new variant (--new-variant NAME)")

    def _initial_state(self, lmp, task: Task, out: Path, final: State):
        """The initial state as ``out/initial.data`` holds it, without parsing that file.

        The deck keeps the aggregate's positions at the moment it writes initial.data (fix
        ``fam_x0``, store/state) and the box (variable ``fam_box0``, full precision); the
        bonds are those of the aggregate file (the deck changes none before it writes); IDs,
        types and molecules are those of ``final``, gathered from the same instance in the
        same (ID) order.  The analysis sees the same numbers as from the file
        (tests/test_campaign.py); a deck without these falls back to reading initial.data.
        """
        n = int(lmp.get_natoms())
        try:
            if n == 0 or len(final.ids) != n or "fam_x0" not in lmp.available_ids("fix"):
                raise KeyError("fam_x0")
            box = [float(v) for v in str(lmp.extract_variable("fam_box0")).split()]
            if len(box) != 6:
                raise ValueError("fam_box0")
        except Exception:  # noqa: BLE001
            return state_from_datafile(out / "initial.data", "fam")
        x0 = np.ctypeslib.as_array(lmp.gather("f_fam_x0", 1, 3)).reshape(n, 3).copy()
        L = np.array([box[1] - box[0], box[3] - box[2], box[5] - box[4]])
        bonds = self._agg_bonds(task.agg)
        if task.model == "jkr":       # + unbonded spheres that overlap after the JKR scaling
            bonds = initial_contacts(final.ids[final.types == 1], x0[final.types == 1], bonds,
                                     float(lmp.extract_variable("fam_dp")))
        return State(ids=final.ids, types=final.types, mol=final.mol, x=x0, v=None,
                     bonds=bonds, box_lengths=L, periodic=(True, True, True),
                     wall_type=final.wall_type)     # the highest type (polydisperse: K + 1)

    def _agg_bonds(self, path: str) -> np.ndarray:
        """Bonds (type, a, b) of an aggregate file, cached by path and modification time."""
        p = Path(path)
        key = (str(p), p.stat().st_mtime_ns)
        if key not in self._bonds_cache:
            d = read_data(p)
            self._bonds_cache[key] = np.array(d.bonds(), dtype=np.int64).reshape(-1, 3)
        return self._bonds_cache[key]

    @staticmethod
    def _fix_topo(lmp) -> tuple:
        """(broken, formed) from fix ``topo`` (None if the deck has no such fix)."""
        try:
            from lammps import LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR

            if "topo" not in lmp.available_ids("fix"):
                return None, None
            b = lmp.extract_fix("topo", LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR, 0)
            f = lmp.extract_fix("topo", LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR, 1)
            return int(round(b)), int(round(f))
        except Exception:  # noqa: BLE001
            return None, None

    def _row(self, task: Task, obs: dict, topo: tuple, run_time: float) -> dict:
        lmp = self.lmp
        rel = Path(task.agg)
        agg = str(rel.relative_to(ROOT)) if rel.is_relative_to(ROOT) else str(rel)
        row = {
            "task_key": task.key, "task_index": task.index, "case_id": task.case, "U": task.U,
            "agg": agg, "agg_index": task.agg_index, "orientation": task.orientation,
            "seed": task.seed, "angle": task.angle, "deck": task.deck, "model": task.model,
            "lmp_bonds_broken": topo[0], "lmp_bonds_formed": topo[1],
            "observables": obs, "run_time": run_time,
            "lammps_version": str(lmp.version()) if lmp is not None else None,
            "fam_version": fam_version(), "host": self.host, "rank": self.rank,
            "finished_at": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        }
        row.update(observables.from_analysis(obs))     # the store's observable columns
        return row
