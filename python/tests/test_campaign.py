"""Campaigns from Python: the runner's table, locally and on a Dask
LocalCluster of 2 worker processes, which must be the same table."""

from __future__ import annotations

import csv
import os

import pytest
from dask.distributed import Client, LocalCluster

import anytime_rmpc as ar

TINY = """
name = "tiny"
scenario = "paper-scaled-cost"
steps = 6
[grid]
alpha = [0.0, 100.0]
estimator = ["uniform", "vertex"]
seeds = 3
[controllers]
rules = ["paper", "value"]
"""


def rows(path: str) -> list[dict[str, str]]:
    """The table without its wall-time column, in a canonical order."""
    with open(path, newline="") as f:
        table = [dict(r) for r in csv.DictReader(f)]
    for r in table:
        r.pop("time_s")
    return sorted(table, key=lambda r: (int(r["run"]), r["controller"]))


@pytest.fixture()
def spec(tmp_path):
    p = tmp_path / "tiny.toml"
    p.write_text(TINY)
    return p


def test_local_campaign_writes_the_table(spec, tmp_path):
    path = ar.campaign(spec, tmp_path / "local", figures=False)
    table = rows(path)
    # 2 alpha x 2 estimators x 3 seeds = 12 runs, 2 rules + 3 fixed modes each.
    assert len(table) == 12 * 5
    assert {r["controller"] for r in table} >= {"anytime:paper", "anytime:value"}
    assert all(int(r["infeasible_steps"]) == 0 for r in table if r["status"] == "ok")
    # Running again resumes: nothing left to do, the same table.
    assert ar._core.campaign_run(spec, tmp_path / "local", figures=False) == 0
    assert rows(path) == table


def test_bad_campaign_files_raise_with_the_field(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text(TINY.replace("seeds = 3", "seeds = 3\nspeed = 1"))
    with pytest.raises(ar.RmpcError, match="speed"):
        ar.campaign(p, tmp_path / "bad")


def test_dask_campaign_equals_the_single_machine_table(spec, tmp_path):
    single = rows(ar.campaign(spec, tmp_path / "single", figures=False))
    with LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster, Client(cluster) as client:
        assert len(client.scheduler_info()["workers"]) == 2
        path = ar.campaign(spec, tmp_path / "dask", client=client, figures=False)
    assert rows(path) == single
    # Both shards ran, one per worker.
    shards = sorted(os.listdir(str(tmp_path / "dask") + ".shards"))
    assert shards == ["shard-1", "shard-2"]
    with open(os.path.join(tmp_path / "single", "cells.csv")) as a, open(
        os.path.join(tmp_path / "dask", "cells.csv")
    ) as b:
        assert a.read() == b.read()
