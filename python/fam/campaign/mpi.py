"""Run a campaign on one process or on K MPI ranks (``mpirun -np K fam campaign ...``).

Serial: one :class:`~fam.campaign.driver.ImpactRunner` runs the pending tasks in order.

MPI (mpi4py, started under ``mpirun``): a master/worker task queue with dynamic load
balancing (impact costs differ by orders of magnitude between velocities and cases).

* Every rank is a worker with its own LAMMPS instance on ``MPI.COMM_SELF``.
* Rank 0 also runs the master in a service thread (MPI_THREAD_MULTIPLE, which the mpich
  wheel and mpi4py provide): it owns the SQLite store, hands out one task at a time to the
  rank that asks, and stores the row it gets back.  LAMMPS releases the GIL while it runs
  (ctypes), so the master answers while rank 0 computes.  If the MPI library offers less
  than MPI_THREAD_MULTIPLE, rank 0 is a pure master instead.
* All waits poll with short sleeps (MPICH's blocking waits spin a core, which would steal
  CPU from the impacts).
* Only rank 0 touches the store and generates missing aggregate populations, so K ranks
  need no shared-filesystem locking beyond the scratch folder.

Results do not depend on the number of ranks: a row is a function of its task only
(tests/test_campaign.py checks 1 rank == 2 ranks).
"""

from __future__ import annotations

import os
import threading
import time
import traceback
from collections import deque
from pathlib import Path

from fam.campaign.config import CampaignConfig, Task
from fam.campaign.driver import ImpactRunner
from fam.campaign.store import ResultStore

TAG_REQ, TAG_TASK = 11, 12
POLL = 0.0005  # s between polls of a pending MPI message

_MPI_ENV = ("PMI_RANK", "PMI_SIZE", "PMIX_RANK", "OMPI_COMM_WORLD_SIZE", "MPI_LOCALNRANKS",
            "HYDRA_CONTROL_FD")


def under_mpirun() -> bool:
    """True when this process was started by an MPI launcher."""
    return any(k in os.environ for k in _MPI_ENV)


def _progress(total: int, initial: int, verbose: bool, desc: str):
    if not verbose:
        return None
    from tqdm import tqdm

    return tqdm(total=total, initial=initial, desc=desc, unit="impact", smoothing=0.1,
                dynamic_ncols=True)


def _prepare(cfg: CampaignConfig, store: ResultStore, verbose: bool):
    cfg.ensure_aggregates(verbose=verbose)
    tasks = cfg.tasks()
    done = store.done_keys()
    pending = [t for t in tasks if t.key not in done]
    store.set_meta(f"config:{cfg.name}", cfg.raw)
    return tasks, pending


def run_campaign(cfg: CampaignConfig, db: str | Path, workdir: str | Path | None = None,
                 verbose: bool = True, keep: bool = False, limit: int | None = None,
                 use_mpi: bool | None = None, fresh_instance: bool = False) -> dict:
    """Run every pending task of ``cfg`` into the store ``db``.

    Parameters
    ----------
    cfg : CampaignConfig
    db : str or Path
        SQLite store (created if missing; finished tasks are skipped: resumable).
    workdir : str or Path, optional
        Scratch folder for per-impact output (default ``<db>.work``).
    verbose : bool
        Progress bar with rate and ETA (tqdm) on rank 0.
    keep : bool
        Keep each impact's initial/final data files under ``workdir``.
    limit : int, optional
        Run at most this many pending tasks (then stop; the rest stays pending).
    use_mpi : bool, optional
        Force (True) or forbid (False) MPI; default: MPI when started by ``mpirun`` with
        more than one rank.
    fresh_instance : bool
        New LAMMPS instance per impact instead of ``clear`` (see
        :class:`~fam.campaign.driver.ImpactRunner`).

    Returns
    -------
    dict
        On rank 0: ``total``, ``done_before``, ``ran``, ``failed``, ``elapsed`` (s),
        ``ranks``.  On other ranks: ``{"rank": r}``.
    """
    db = Path(db).resolve()
    workdir = Path(workdir).resolve() if workdir else db.with_name(db.name + ".work")
    if use_mpi is None:
        use_mpi = under_mpirun()
    if use_mpi:
        from mpi4py import MPI

        if MPI.COMM_WORLD.Get_size() > 1:
            return _run_mpi(cfg, db, workdir, verbose, keep, limit, fresh_instance)
    return _run_serial(cfg, db, workdir, verbose, keep, limit, fresh_instance)


def _run_serial(cfg, db, workdir, verbose, keep, limit, fresh) -> dict:
    t0 = time.perf_counter()
    store = ResultStore(db)
    tasks, pending = _prepare(cfg, store, verbose)
    done_before = len(tasks) - len(pending)
    if limit is not None:
        pending = pending[:limit]
    bar = _progress(len(tasks), done_before, verbose, cfg.name)
    runner = ImpactRunner(workdir, keep=keep, rank=0, fresh_instance=fresh)
    ran = failed = 0
    try:
        for task in pending:
            try:
                row = runner.run(task)
            except Exception as exc:  # noqa: BLE001  (a failed impact must not stop the farm)
                failed += 1
                store.record_failure(task.key, cfg.name, f"{exc}\n{traceback.format_exc()}")
                if verbose:
                    print(f"\ncampaign: {exc}", flush=True)
                continue
            row["campaign"] = cfg.name
            store.insert(row)
            ran += 1
            if bar is not None:
                bar.update(1)
    finally:
        runner.close()
        if bar is not None:
            bar.close()
        store.close()
    return {"total": len(tasks), "done_before": done_before, "ran": ran,
            "failed": failed, "elapsed": time.perf_counter() - t0, "ranks": 1}


def _wait(req):
    """Poll a nonblocking request with short sleeps; return its result."""
    while True:
        done, value = req.test()
        if done:
            return value
        time.sleep(POLL)


def _worker(comm, runner: ImpactRunner, campaign: str) -> None:
    """Ask rank 0 for tasks until it answers None; send back rows or failures."""
    msg = ("ready", None)
    while True:
        _wait(comm.isend(msg, dest=0, tag=TAG_REQ))
        task = _wait(comm.irecv(source=0, tag=TAG_TASK))
        if task is None:
            return
        task = Task.from_dict(task)
        try:
            row = runner.run(task)
            row["campaign"] = campaign
            msg = ("result", row)
        except Exception as exc:  # noqa: BLE001  (a failed impact must not stop the farm)
            msg = ("failure", (task.key, f"{exc}\n{traceback.format_exc()}"))


def _serve(comm, workdir, keep, rank: int, fresh, campaign: str) -> None:
    """Run tasks as a worker of ``comm`` in a rank-local LAMMPS (COMM_SELF) until told to stop."""
    from mpi4py import MPI

    runner = ImpactRunner(workdir, comm=MPI.COMM_SELF, keep=keep, rank=rank, fresh_instance=fresh)
    try:
        _worker(comm, runner, campaign)
    finally:
        runner.close()


def _master(comm, pending: deque, store: ResultStore, nworkers: int, bar, campaign: str,
            counters: dict) -> None:
    from mpi4py import MPI

    status = MPI.Status()
    active = nworkers
    while active > 0:
        if not comm.iprobe(source=MPI.ANY_SOURCE, tag=TAG_REQ, status=status):
            time.sleep(POLL)
            continue
        src = status.Get_source()
        kind, payload = comm.recv(source=src, tag=TAG_REQ)
        # the worker gets its next task first, then the result is stored (the commit's
        # fsync does not hold the worker up)
        if pending:
            _wait(comm.isend(pending.popleft().as_dict(), dest=src, tag=TAG_TASK))
        else:
            _wait(comm.isend(None, dest=src, tag=TAG_TASK))
            active -= 1
        if kind == "result":
            store.insert(payload)
            counters["ran"] += 1
            if bar is not None:
                bar.update(1)
        elif kind == "failure":
            store.record_failure(payload[0], campaign, payload[1], rank=src)
            counters["failed"] += 1


def _run_mpi(cfg, db, workdir, verbose, keep, limit, fresh) -> dict:
    from mpi4py import MPI

    comm = MPI.COMM_WORLD.Dup()
    rank, size = comm.Get_rank(), comm.Get_size()
    threaded = MPI.Query_thread() >= MPI.THREAD_MULTIPLE
    t0 = time.perf_counter()
    if rank != 0:
        comm.barrier()                          # rank 0 has prepared aggregates and tasks
        _serve(comm, workdir, keep, rank, fresh, cfg.name)
        comm.barrier()
        comm.Free()
        return {"rank": rank}
    store = ResultStore(db)
    try:
        tasks, pending = _prepare(cfg, store, verbose)
    except BaseException:
        comm.Abort(1)
        raise
    done_before = len(tasks) - len(pending)
    if limit is not None:
        pending = pending[:limit]
    comm.barrier()
    bar = _progress(len(tasks), done_before, verbose, f"{cfg.name} [{size} ranks]")
    counters = {"ran": 0, "failed": 0}
    queue = deque(pending)
    nworkers = size if threaded else size - 1
    if threaded:
        th = threading.Thread(target=_master, name="fam-campaign-master", daemon=True,
                              args=(comm, queue, store, nworkers, bar, cfg.name, counters))
        th.start()
        _serve(comm, workdir, keep, 0, fresh, cfg.name)
        th.join()
    else:
        _master(comm, queue, store, nworkers, bar, cfg.name, counters)
    if bar is not None:
        bar.close()
    store.close()
    comm.barrier()
    comm.Free()
    return {"total": len(tasks), "done_before": done_before, "ran": counters["ran"],
            "failed": counters["failed"], "elapsed": time.perf_counter() - t0, "ranks": size}
