"""Robust MPC with anytime estimation, from Python.

A thin front over the anytime-rmpc Rust crates (every computation is
theirs; see ``python/README.md``)::

    import anytime_rmpc as ar

    s = ar.Scenario.builtin("paper-scaled-cost")
    tables = ar.build_tables(s)                    # offline, once (GIL released)
    ctrl = ar.Controller(tables)                   # Algorithm 1
    u, next_mode, info = ctrl.step(x_hat)          # online, every period
    trace = ar.simulate(s, tables=tables)          # what `rmpc simulate` runs
    df = trace.to_pandas()                         # the columns of trace.csv

Mode numbers are 1-based everywhere, as in the scenario files and
``trace.csv``.
"""

from __future__ import annotations

from typing import Any

from ._core import (
    BUILTIN_SCENARIOS,
    Controller,
    Disturbance,
    Estimator,
    Plant,
    Progress,
    Scenario,
    StepInfo,
    Tables,
    Trace,
    __version__,
    build_tables,
    simulate,
)
from ._campaign import campaign
from ._errors import InfeasibleStartError, OfflineError, RmpcError, ScenarioError

__all__ = [
    "BUILTIN_SCENARIOS",
    "Controller",
    "Disturbance",
    "Estimator",
    "InfeasibleStartError",
    "OfflineError",
    "Plant",
    "Progress",
    "RmpcError",
    "Scenario",
    "ScenarioError",
    "StepInfo",
    "Tables",
    "Trace",
    "__version__",
    "build_tables",
    "campaign",
    "load_scenario",
    "simulate",
]


def load_scenario(source: Any) -> Scenario:
    """A scenario from a ``Scenario``, a dict, a path (``str`` or
    ``os.PathLike``) to a TOML file, a built-in name, or TOML text (a
    ``str`` containing a newline or ``=``)."""
    return Scenario.load(source)
