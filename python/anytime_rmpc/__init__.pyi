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
