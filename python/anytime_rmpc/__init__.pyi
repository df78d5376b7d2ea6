import os
from typing import Any

from ._core import (
    BUILTIN_SCENARIOS as BUILTIN_SCENARIOS,
    Controller as Controller,
    Disturbance as Disturbance,
    Estimator as Estimator,
    Plant as Plant,
    Progress as Progress,
    Scenario as Scenario,
    ScenarioLike,
    StepInfo as StepInfo,
    Tables as Tables,
    Trace as Trace,
    __version__ as __version__,
    build_tables as build_tables,
    simulate as simulate,
)
from ._errors import InfeasibleStartError as InfeasibleStartError, OfflineError as OfflineError, RmpcError as RmpcError, ScenarioError as ScenarioError

__all__: list[str]

def load_scenario(source: ScenarioLike) -> Scenario: ...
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
    """Runs a campaign locally, or as shards on a Dask cluster merged into
    the single-machine table; returns the path of ``runs.csv``."""
