"""Campaigns from Python: locally, or as shards on a Dask cluster.

Every run is the Rust campaign runner's (``anytime-rmpc-campaign``); this
module only decides where the shards run and merges them with the runner's
own ``merge``, so the table is exactly the one ``rmpc campaign`` writes.
"""

from __future__ import annotations

import os
from typing import Any

from . import _core


def _run_shard(
    file: str, out: str, k: int, n: int, cache_dir: str | None
) -> int:
    """One shard, in a worker process (a module-level function, so that
    Dask pickles it by reference)."""
    return _core.campaign_run(
        file, out, shard=(k, n), jobs=1, figures=False, cache_dir=cache_dir
    )


def campaign(
    file: str | os.PathLike[str],
    out: str | os.PathLike[str],
    *,
    shard: tuple[int, int] | None = None,
    jobs: int | None = None,
    figures: bool = True,
    cache_dir: str | os.PathLike[str] | None = None,
    client: Any = None,
    shards: int | None = None,
) -> str:
    """Runs the campaign file ``file`` into the folder ``out`` (resuming
    the runs already there) and returns the path of its ``runs.csv``.

    Without ``client`` the runs go in parallel on this machine (``jobs``
    threads), as ``rmpc campaign``. With a ``dask.distributed.Client`` the
    campaign is cut into ``shards`` shards (default: one per worker), each
    run as a Dask task into ``<out>.shards/shard-<k>``, and merged into
    ``out``: the table equals the single-machine one row for row (up to the
    wall-time column ``time_s``). The workers must see ``file``, the output
    folders and the cache on a shared file system (as on one machine, or an
    NFS home on a Slurm cluster).
    """
    file = os.fspath(file)
    out = os.fspath(out)
    cache = os.fspath(cache_dir) if cache_dir is not None else None
    if client is None:
        _core.campaign_run(
            file, out, shard=shard, jobs=jobs, figures=figures, cache_dir=cache
        )
        return os.path.join(out, "runs.csv")
    if shard is not None:
        raise ValueError("give either `shard` or `client`, not both")
    n = shards if shards is not None else max(1, len(client.scheduler_info()["workers"]))
    if n < 1:
        raise ValueError(f"shards must be at least 1, got {n}")
    parts = [os.path.join(out + ".shards", f"shard-{k}") for k in range(1, n + 1)]
    futures = [
        client.submit(_run_shard, file, p, k, n, cache, pure=False, key=f"rmpc-shard-{k}-of-{n}-{os.path.abspath(out)}")
        for k, p in zip(range(1, n + 1), parts)
    ]
    client.gather(futures)
    _core.campaign_merge(parts, out, figures=figures)
    return os.path.join(out, "runs.csv")
