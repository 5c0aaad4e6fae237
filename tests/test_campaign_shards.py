"""Campaign shards (``--shard K/N``), ``fam merge`` and the store's journal choice.

* the N shards of a campaign are disjoint, cover every task once, and with ``fam merge``
  give exactly the rows of one unsharded run (volatile columns aside), exported to Parquet
  alike; a shard on 2 MPI ranks gives the rows of the shard on 1;
* merge refuses, leaving OUT as it was: a shard run with another config or other
  provenance under the same variant, duplicate rows that disagree, OUT among its parts;
  identical duplicates (a part merged twice) are stored once;
* ``--shard`` errors: malformed, K out of 1..N, with ``--summary``;
* the journal: WAL on a local filesystem, the rollback journal on a network filesystem type
  and with ``--journal delete``.

Impacts are tiny (8 particles, tmax 1 ns, 6 impacts).
"""

from __future__ import annotations

import json
import shutil
import sqlite3

import pytest

from conftest import ROOT, assert_clean_failure, run_fam, snapshot
from fam.campaign import store as store_mod
from fam.campaign.config import CampaignConfig
from fam.campaign.merge import merge_stores, rows_disagree
from fam.campaign.shard import parse_shard, select
from fam.campaign.store import ResultStore

NSHARDS = 3


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """A tiny config, its unsharded run and its NSHARDS shard runs."""
    from fam.aggregate.population import case_dp_df, write_population

    t = tmp_path_factory.mktemp("shards")
    dp, df = case_dp_df(6)
    write_population(t / "pop", 8, dp, df, count=1, seed=3)
    cfg = {"name": "sh", "cases": [6], "velocities": [2.0, 20.0, 150.0], "orientations": 2,
           "seed": 7, "aggregates": [str(t / "pop" / "agg_00.data")], "profile": "spec",
           "deck": {"tmax": 1.0}}
    (t / "cfg.json").write_text(json.dumps(cfg))
    whole = t / "whole.sqlite"
    proc = run_fam(["campaign", t / "cfg.json", "--db", whole, "--quiet"], cwd=ROOT,
                   timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    parts = []
    for k in range(1, NSHARDS + 1):
        db = t / f"part{k}.sqlite"
        proc = run_fam(["campaign", t / "cfg.json", "--db", db, "--quiet", "--shard",
                        f"{k}/{NSHARDS}"], cwd=ROOT, timeout=300)
        assert proc.returncode == 0, proc.stderr[-3000:]
        assert f"shard {k}/{NSHARDS}" in proc.stdout
        parts.append(db)
    return {"dir": t, "cfg": t / "cfg.json", "raw": cfg, "whole": whole, "parts": parts}


def _stable(db):
    with ResultStore(db, create=False) as st:
        return st.rows(volatile=False)


def _copy(src, dst):
    shutil.copy(src, dst)
    return dst


# --------------------------------------------------------------------------- shards

def test_parse_shard_accepts_k_of_n_and_refuses_the_rest():
    assert parse_shard("1/1") == (1, 1)
    assert parse_shard(" 3 / 8 ") == (3, 8)
    for bad, pattern in (("0/4", "K must be from 1 to N=4"), ("5/4", "K must be from 1 to"),
                         ("2/0", "N must be >= 1"), ("2", "give K/N"), ("a/b", "give K/N"),
                         ("-1/4", "give K/N"), ("1/4/2", "give K/N")):
        with pytest.raises(ValueError, match=pattern):
            parse_shard(bad)


def test_shards_are_disjoint_and_cover_every_task_round_robin():
    cfg = CampaignConfig.from_dict({"name": "s", "cases": [1, 2], "velocities": [1, 10, 100],
                                    "aggregates": ["inputs/aggregates/default.data"],
                                    "orientations": 5})
    tasks = cfg.tasks()
    for n in (1, 2, 7, len(tasks), len(tasks) + 3):
        slices = [select(tasks, k, n) for k in range(1, n + 1)]
        keys = [t.key for s in slices for t in s]
        assert sorted(keys) == sorted(t.key for t in tasks)      # every task exactly once
        sizes = [len(s) for s in slices]
        assert max(sizes) - min(sizes) <= 1                      # balanced
    # round robin: every shard of 3 sees every velocity of case 1
    for k in (1, 2, 3):
        assert {t.U for t in select(tasks, k, 3) if t.case == 1} == {1.0, 10.0, 100.0}


@pytest.mark.usefixtures("fam_plugin")
def test_shards_plus_merge_give_the_rows_of_one_run(runs, tmp_path):
    counts = [len(_stable(p)) for p in runs["parts"]]
    assert sum(counts) == len(_stable(runs["whole"])) == 6 and min(counts) == 2
    out = tmp_path / "merged.sqlite"
    proc = run_fam(["merge", out, *runs["parts"]], cwd=ROOT, timeout=120)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "6 rows added" in proc.stdout
    assert _stable(out) == _stable(runs["whole"])
    with ResultStore(out, create=False) as st, ResultStore(runs["whole"], create=False) as w:
        assert [v["provenance"] for v in st.variants()] == \
            [v["provenance"] for v in w.variants()]
    # the merged store resumes like the unsharded one (same variant, nothing pending) ...
    proc = run_fam(["campaign", runs["cfg"], "--db", out, "--quiet"], cwd=ROOT, timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "0 impacts run, 6 already stored" in proc.stdout
    # ... and exports to Parquet the rows of the unsharded run
    pq = pytest.importorskip("pyarrow.parquet")
    for db in (out, runs["whole"]):
        proc = run_fam(["campaign", runs["cfg"], "--db", db, "--summary", "--export",
                        "parquet"], cwd=ROOT, timeout=120)
        assert proc.returncode == 0, proc.stderr[-3000:]
    a = pq.read_table(out.with_suffix(".parquet")).to_pylist()
    b = pq.read_table(runs["whole"].with_suffix(".parquet")).to_pylist()
    drop = ("run_time", "host", "rank", "finished_at")
    assert [{k: v for k, v in r.items() if k not in drop} for r in a] == \
        [{k: v for k, v in r.items() if k not in drop} for r in b]


@pytest.mark.usefixtures("fam_plugin")
def test_a_shard_on_two_ranks_gives_the_rows_of_one_rank(runs, tmp_path, mpi):
    import sys

    db = tmp_path / "mpi_part2.sqlite"
    mpi.run(2, [sys.executable, "-m", "fam.cli", "campaign", str(runs["cfg"]), "--db", str(db),
                "--quiet", "--shard", f"2/{NSHARDS}"], cwd=ROOT, timeout=300)
    assert _stable(db) == _stable(runs["parts"][1])


@pytest.mark.usefixtures("fam_plugin")
def test_merge_twice_stores_identical_rows_once(runs, tmp_path):
    out = tmp_path / "m.sqlite"
    info = merge_stores(out, runs["parts"][:2], verbose=False)
    assert info["added"] == len(_stable(runs["parts"][0])) + len(_stable(runs["parts"][1]))
    info = merge_stores(out, runs["parts"], verbose=False)      # parts 1, 2 again, and 3
    assert info["duplicates"] == info["total"] - info["added"] and info["total"] == 6
    assert _stable(out) == _stable(runs["whole"])


@pytest.mark.usefixtures("fam_plugin")
def test_merge_refuses_a_shard_of_another_config(runs, tmp_path):
    raw = dict(runs["raw"], deck={"tmax": 0.5})
    (tmp_path / "other.json").write_text(json.dumps(raw))
    other = tmp_path / "other.sqlite"
    proc = run_fam(["campaign", tmp_path / "other.json", "--db", other, "--quiet", "--shard",
                    f"2/{NSHARDS}", "--limit", "1"], cwd=ROOT, timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    out = _copy(runs["parts"][0], tmp_path / "out.sqlite")
    before = snapshot(tmp_path)["out.sqlite"]
    proc = run_fam(["merge", out, other], cwd=ROOT, timeout=120)
    assert_clean_failure(proc, r"variant 'sh' was run with other inputs .*config key 'deck'")
    assert snapshot(tmp_path)["out.sqlite"] == before
    assert not (tmp_path / "out.sqlite.merging").exists()


@pytest.mark.usefixtures("fam_plugin")
def test_merge_refuses_other_provenance_and_leaves_out_unchanged(runs, tmp_path):
    """A shard run with another plugin (its provenance differs, the config does not)."""
    part = _copy(runs["parts"][1], tmp_path / "p2.sqlite")
    con = sqlite3.connect(part)
    prov = json.loads(con.execute("SELECT provenance FROM variants").fetchone()[0])
    prov["plugin"]["sha256"] = "0" * 64
    con.execute("UPDATE variants SET provenance = ?", (json.dumps(prov, sort_keys=True),))
    con.commit()
    con.close()
    out = tmp_path / "new.sqlite"
    proc = run_fam(["merge", out, runs["parts"][0], part], cwd=ROOT, timeout=120)
    assert_clean_failure(proc, r"variant 'sh' was run with other inputs in .*p2.sqlite.*plugin")
    assert not out.exists() and not (tmp_path / "new.sqlite.merging").exists()
    out = _copy(runs["parts"][0], tmp_path / "kept.sqlite")
    rows = _stable(out)
    proc = run_fam(["merge", out, runs["parts"][2], part], cwd=ROOT, timeout=120)
    assert_clean_failure(proc, r"plugin")
    assert _stable(out) == rows                                  # part 3 was not added either


@pytest.mark.usefixtures("fam_plugin")
def test_merge_refuses_duplicate_rows_that_disagree(runs, tmp_path):
    part = _copy(runs["parts"][0], tmp_path / "p1x.sqlite")
    con = sqlite3.connect(part)
    key = con.execute("SELECT task_key FROM impacts LIMIT 1").fetchone()[0]
    con.execute("UPDATE impacts SET rg_mean = rg_mean * 1.01, host = 'elsewhere' "
                "WHERE task_key = ?", (key,))
    con.commit()
    con.close()
    out = tmp_path / "o.sqlite"
    proc = run_fam(["merge", out, runs["parts"][0], part], cwd=ROOT, timeout=120)
    assert_clean_failure(proc, rf"task {key} .*other results .*rg_mean")
    assert not out.exists()
    # a volatile column (host, run time) or a float within the tolerance is no disagreement
    a = {c: None for c in store_mod.NAMES} | {"rg_mean": 1.0, "host": "a", "zeta": 2.0}
    assert rows_disagree(a, a | {"host": "b", "rg_mean": 1.0 + 1e-13}) == []
    assert rows_disagree(a, a | {"zeta": 2.001}) == ["zeta"]


def test_merge_refuses_bad_arguments(tmp_path):
    db = tmp_path / "a.sqlite"
    ResultStore(db).close()
    for argv, pattern in ((["merge", db, db], "is the output store"),
                          (["merge", tmp_path / "o.sqlite", db, db], "given twice"),
                          (["merge", tmp_path / "o.sqlite", tmp_path / "none.sqlite"],
                           "none.sqlite not found")):
        assert_clean_failure(run_fam(argv, cwd=ROOT, timeout=60), pattern)
    (tmp_path / "junk.sqlite").write_text("not a store")
    assert_clean_failure(run_fam(["merge", tmp_path / "o.sqlite", tmp_path / "junk.sqlite"],
                                 cwd=ROOT, timeout=60), "not a FAM results store")


@pytest.mark.parametrize("shard, pattern", [
    ("0/3", "K must be from 1 to N=3"), ("4/3", "K must be from 1 to N=3"),
    ("x", "give K/N"), ("1/0", "N must be >= 1")])
def test_campaign_shard_argument_errors(tmp_path, shard, pattern):
    proc = run_fam(["campaign", "inputs/campaigns/reduced.json", "--db", tmp_path / "s.sqlite",
                    "--shard", shard], cwd=ROOT, timeout=60)
    assert_clean_failure(proc, pattern)
    assert not (tmp_path / "s.sqlite").exists()


def test_campaign_shard_with_summary_is_refused(tmp_path):
    proc = run_fam(["campaign", "inputs/campaigns/reduced.json", "--db", tmp_path / "s.sqlite",
                    "--summary", "--shard", "1/2"], cwd=ROOT, timeout=60)
    assert_clean_failure(proc, "--summary only reads the store.*--shard")


def test_shard_needs_populations_written_first(tmp_path):
    cfg = {"name": "gen", "cases": [6], "velocities": [10], "orientations": 1,
           "aggregates": {"dir": str(tmp_path / "pop{case}"), "count": 1,
                          "generate": {"N": 8, "seed": 1}}}
    (tmp_path / "c.json").write_text(json.dumps(cfg))
    proc = run_fam(["campaign", tmp_path / "c.json", "--db", tmp_path / "s.sqlite", "--shard",
                    "1/2"], cwd=ROOT, timeout=60)
    assert_clean_failure(proc, r"--shard needs its aggregate populations written .*--limit 0")
    assert not (tmp_path / "pop6").exists() and not (tmp_path / "s.sqlite").exists()


# --------------------------------------------------------------------------- journal

def test_journal_wal_locally_delete_on_network_filesystems(tmp_path, monkeypatch):
    db = tmp_path / "j.sqlite"
    with ResultStore(db) as st:
        assert st.journal == "wal"
    with ResultStore(db, journal="delete") as st:               # a WAL store switched back
        assert st.journal == "delete"
        assert st.conn.execute("PRAGMA journal_mode").fetchone()[0] == "delete"
    monkeypatch.setattr(store_mod, "filesystem_type", lambda path: "nfs4")
    assert store_mod.journal_mode(db) == "delete"
    with ResultStore(tmp_path / "n.sqlite") as st:
        assert st.conn.execute("PRAGMA journal_mode").fetchone()[0] == "delete"
    monkeypatch.setenv("FAM_STORE_JOURNAL", "wal")
    assert store_mod.journal_mode(db) == "wal"
    monkeypatch.setenv("FAM_STORE_JOURNAL", "memory")
    with pytest.raises(ValueError, match="FAM_STORE_JOURNAL"):
        store_mod.journal_mode(db)
    with pytest.raises(ValueError, match="use one of auto, wal, delete"):
        store_mod.journal_mode(db, "off")


def test_filesystem_type_of_a_path_and_of_a_missing_one(tmp_path):
    kind = store_mod.filesystem_type(tmp_path)
    assert kind is not None
    assert store_mod.filesystem_type(tmp_path / "not" / "yet" / "x.sqlite") == kind
    assert store_mod.filesystem_type("/proc/self") == "proc"


def test_shards_run_as_a_hyperqueue_task_array(runs, tmp_path):
    """The Python form of docs/campaign.md's HyperQueue example, on a local HyperQueue
    cluster (its server and one 2-core worker started by the hyperqueue module, no Slurm):
    the NSHARDS shards as one job of NSHARDS tasks, then fam merge; the rows are those of
    one unsharded run."""
    hq = pytest.importorskip("hyperqueue")
    from hyperqueue.cluster import LocalCluster, WorkerConfig

    import sys

    from fam import lmp as famlmp

    env = famlmp.subprocess_env({"OMP_NUM_THREADS": "1"})
    (tmp_path / "logs").mkdir()
    job = hq.Job(default_workdir=str(ROOT))
    for k in range(1, NSHARDS + 1):
        job.program([sys.executable, "-m", "fam.cli", "campaign", str(runs["cfg"]),
                     "--shard", f"{k}/{NSHARDS}", "--db", str(tmp_path / f"part_{k}.sqlite"),
                     "--workdir", str(tmp_path / f"work_{k}"), "--quiet"],
                    env=env, stdout=str(tmp_path / "logs" / f"{k}.out"),
                    stderr=str(tmp_path / "logs" / f"{k}.err"))
    with LocalCluster(server_dir=str(tmp_path / "hq"), worker_config=WorkerConfig(cores=2)) as c:
        client = c.client()
        ok = client.wait_for_jobs([client.submit(job)], raise_on_error=False)
    logs = "\n".join(p.read_text()[-1500:] for p in sorted((tmp_path / "logs").glob("*")))
    assert ok, logs
    parts = sorted(tmp_path.glob("part_*.sqlite"))
    assert len(parts) == NSHARDS, logs
    out = tmp_path / "merged.sqlite"
    proc = run_fam(["merge", out, *parts], cwd=ROOT, timeout=120)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert _stable(out) == _stable(runs["whole"])
