"""Type stubs of the Rust extension ``anytime_rmpc._core``.

Mode numbers are 1-based everywhere. Arrays are ``float64`` numpy arrays
unless stated otherwise.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Mapping
from typing import Any, Literal, Protocol, TypedDict

import numpy as np
import numpy.typing as npt

__version__: str
BUILTIN_SCENARIOS: list[str]

FloatArray = npt.NDArray[np.float64]
ArrayLike = npt.ArrayLike
ScenarioLike = Scenario | Mapping[str, Any] | str | os.PathLike[str]

class _Bar(Protocol):
    """A tqdm-like progress bar."""

    total: int | float | None
    def update(self, n: int = 1) -> Any: ...

ProgressArg = Callable[[Progress], Any] | _Bar | None

class Scenario:
    """A complete closed-loop experiment, validated exactly as ``rmpc``
    validates scenario files. Immutable; ``replace`` returns a copy.
    Equality compares every field; pickles through its TOML text."""

    @staticmethod
    def builtin(name: str) -> Scenario:
        """``paper``, ``paper-scaled`` or ``paper-scaled-cost``."""
    @staticmethod
    def builtin_toml(name: str) -> str:
        """The shipped TOML text (with comments) of a built-in scenario."""
    @staticmethod
    def load(source: ScenarioLike) -> Scenario:
        """From a Scenario, a dict, a path, a built-in name or TOML text."""
    @staticmethod
    def from_toml(text: str) -> Scenario:
        """Parses and validates TOML text (errors name ``<scenario>``)."""
    @staticmethod
    def from_file(path: str | os.PathLike[str]) -> Scenario:
        """Reads a TOML file (errors name the file)."""
    @staticmethod
    def from_dict(d: Mapping[str, Any]) -> Scenario:
        """Validates a dict with the layout of a scenario file (numpy arrays
        and scalars, tuples and ``os.PathLike`` values are accepted)."""
    def to_dict(self) -> dict[str, Any]:
        """The layout of a scenario file, as plain Python values."""
    def to_toml(self) -> str:
        """TOML text (without comments)."""
    def replace(self, **fields: Any) -> Scenario:
        """A copy with top-level fields replaced, validated."""
    @property
    def name(self) -> str: ...
    @property
    def n(self) -> int:
        """State dimension."""
    @property
    def m(self) -> int:
        """Input dimension."""
    @property
    def steps(self) -> int: ...
    @property
    def seed(self) -> int: ...
    @property
    def alpha(self) -> float: ...
    @property
    def horizon(self) -> int: ...
    @property
    def initial_mode(self) -> int:
        """1-based."""
    @property
    def period(self) -> float:
        """Sampling period T (s)."""
    @property
    def states(self) -> list[str]:
        """The states' names (``[plant] states``; default ``x1`` … ``xn``):
        a state named ``theta`` is the trace's columns ``x_theta`` and
        ``xhat_theta`` (``x_<i+1>`` and ``xhat_<i+1>`` without names)."""
    @property
    def inputs(self) -> list[str]:
        """The inputs' names (``[plant] inputs``; default ``u1`` … ``um``):
        an input named ``v`` is the trace's column ``u_v`` (``u_<j+1>``
        without names)."""
    @property
    def state_units(self) -> list[str]:
        """The states' units, one per state (``""`` for none)."""
    @property
    def input_units(self) -> list[str]:
        """The inputs' units, one per input (``""`` for none)."""
    @property
    def modes(self) -> list[dict[str, Any]]:
        """``{"mode", "delay", "eps", "penalty"}`` per mode, mode 1 first.

        ``eps`` is a float, or a list of radii (one per state: the box
        ``|e_s| <= r_s``); a mode with an ``error`` shape (a dict with
        ``shape`` = ``"box"``, ``"weighted"`` or ``"polytope"``) has it too.
        """
    @property
    def x0(self) -> FloatArray: ...
    @property
    def u_prev(self) -> FloatArray: ...
    @property
    def q(self) -> FloatArray:
        """Q of the stage cost x'Qx + u'Ru (n × n)."""
    @property
    def r(self) -> FloatArray:
        """R of the stage cost (m × m)."""
    def state_set(self) -> tuple[FloatArray, FloatArray]:
        """S as ``(A, b)``: {x : A x <= b}, unit-norm rows."""
    def input_set(self) -> tuple[FloatArray, FloatArray]:
        """U as ``(A, b)``."""

class Progress:
    """One progress event of the offline work of one mode."""

    mode: int
    modes: int
    delay: float
    eps: float
    phase: Literal["setup", "terminal-cached", "terminal", "verifying", "done", "other"]
    iteration: int | None
    facets: int | None

class Tables:
    """The offline tables of a scenario (immutable; shared by controllers)."""

    @staticmethod
    def load(path: str | os.PathLike[str], scenario: ScenarioLike) -> Tables:
        """Reads a tables file (``rmpc build``, :meth:`save`) for ``scenario``;
        its fingerprint must be that of the scenario's offline problem.
        Raises :class:`OfflineError` naming the file and the damage
        (truncated, corrupted, another version, another problem), or
        ``OSError``."""
    def save(self, path: str | os.PathLike[str]) -> None:
        """Writes the tables file atomically (versioned, checksummed)."""
    @property
    def fingerprint(self) -> str:
        """SHA-256 (hex) of the offline problem, as ``rmpc build`` prints it."""

    @property
    def scenario(self) -> Scenario: ...
    @property
    def n_modes(self) -> int: ...
    @property
    def modes(self) -> FloatArray:
        """K × 3: delay δ, error bound ε, estimation cost π per mode (row i: mode i+1)."""
    @property
    def excluded(self) -> list[dict[str, Any]]:
        """``{"mode", "stage", "cause", "message"}`` per mode removed offline."""
    def is_excluded(self, mode: int) -> bool: ...
    def gain(self, mode: int) -> FloatArray:
        """K(δ), m × (n+m), on z = (x, u_prev)."""
    def gains(self, mode: int) -> npt.NDArray[np.float64]:
        """K_0 … K_{N-1}, shape (N, m, n+m)."""
    def tightening(self, mode: int) -> dict[str, Any]:
        """``c``, ``d``, ``g`` of shape (N+1, rows of Z) (eq. 10/14: Z_j(ε_k, ε)
        has right-hand side b - c[j] - ε d[j] - ε_k g[j]); ``Z_A``, ``Z_b``;
        ``terminal``: ``c``, ``d``, ``g``, ``A``, ``b`` of the terminal rows."""
    def terminal_set(self, mode: int) -> dict[str, Any]:
        """C(δ, ε) of eq. 13: ``A``, ``b``, ``method``, ``iterations``,
        ``facets``, ``verified_margin``."""
    def model(self, mode: int) -> dict[str, FloatArray]:
        """``A``, ``B1``, ``B2`` (eq. 2) and ``A_hat``, ``B_hat``, ``F_hat`` (eq. 8)."""
    def report(self) -> dict[str, Any]:
        """The offline report, as ``rmpc sets --json`` writes it."""

def build_tables(
    scenario: ScenarioLike,
    *,
    progress: ProgressArg = None,
    cache_dir: str | os.PathLike[str] | None = None,
    shipped: bool = True,
) -> Tables:
    """Builds the offline tables with the GIL released. ``progress``: a
    callable taking a :class:`Progress`, or a tqdm bar (its total is set to
    the number of modes). Ctrl-C or an exception in the callback cancels.
    Raises :class:`~anytime_rmpc.ScenarioError`,
    :class:`~anytime_rmpc.OfflineError`."""

class StepInfo:
    """What one step produced besides the input."""

    @property
    def current_mode(self) -> int:
        """The mode that produced this step's estimate."""
    @property
    def feasible(self) -> bool: ...
    @property
    def fallback(self) -> bool:
        """The input is the shifted previous plan of eq. (15)."""
    @property
    def estimate_fault(self) -> Literal["missing", "late", "non-finite"] | None: ...
    @property
    def elapsed_us(self) -> float:
        """Wall time of the Rust step (µs)."""
    @property
    def qp_iterations(self) -> int:
        """Active-set iterations of the step's QP solves, over all modes."""
    @property
    def mode_costs(self) -> list[float | None]:
        """J* + απ per mode (None: infeasible, excluded or not solved)."""
    @property
    def modes(self) -> list[dict[str, Any]]:
        """``{"mode", "status", "cost", "total", "iterations", "elapsed_us"}``
        per solved mode; status is ``solved``, ``infeasible``,
        ``max-iterations``, ``time-limit``, ``numerical-failure`` or
        ``initial-state-rejected``."""

class _Calibration(TypedDict):
    """``Controller.calibration``: median step times each way on a nominal loop from x0."""

    choice: Literal["sequential", "rayon"]
    sequential_us: float
    rayon_us: float
    steps: int
    threads: int


class Controller:
    """Algorithm 1 on shared tables, or the fixed-mode robust MPC of one mode."""

    def __init__(
        self,
        tables: Tables,
        *,
        alpha: float | None = None,
        initial_mode: int | None = None,
        u_prev: ArrayLike | None = None,
        fixed_mode: int | None = None,
        parallel: bool | Literal["sequential", "auto", "rayon"] = False,
        max_iter: int | None = None,
        time_budget: float | None = None,
    ) -> None: ...
    @property
    def calibration(self) -> _Calibration | None:
        """What ``parallel=True`` (``"auto"``) measured when the controller
        was built: the faster way of solving a step's modes; None for any
        other ``parallel``."""
    def step(self, x_hat: ArrayLike | None, *, latency: float | None = None) -> tuple[FloatArray | None, int, StepInfo]:
        """``(u, next_mode, info)``; ``u`` is None when there is no input
        (hold the previous one). ``x_hat=None`` (missing), a non-finite entry
        or ``latency`` above the current mode's delay is an estimate fault:
        the shifted plan of eq. (15) is applied. ValueError for a wrong length."""
    def prime(self, x_hat: ArrayLike) -> None:
        """Warm-starts every solver near ``x_hat`` (``simulate`` primes at x0)."""
    def prepare(self) -> int:
        """The preparation phase after a step (outside its delay): after a
        mode switch, solves the new mode's problems at the predicted next
        state; returns how many problems it solved."""
    def cap_next_step(self) -> None:
        """Caps every solve of the next step to no iteration (fault injection)."""
    def reset(self, mode: int | None = None, u_prev: ArrayLike | None = None) -> None: ...
    @property
    def current_mode(self) -> int: ...
    @property
    def previous_input(self) -> FloatArray: ...
    @property
    def fallback(self) -> bool:
        """Whether the last step applied the shifted plan of eq. (15)."""
    @property
    def alpha(self) -> float: ...
    @property
    def fixed_mode(self) -> int | None: ...
    @property
    def tables(self) -> Tables: ...
    def set_solver_limits(self, max_iter: int | None = None, time_budget: float | None = None) -> None:
        """Caps every later QP solve (iterations; seconds)."""
    def last_solution(self) -> dict[str, Any] | None:
        """``inputs`` (m × (N+1)), ``states`` ((n+m) × (N+2)), ``cost``."""

class Estimator:
    """The simulated anytime estimator of a scenario (the stream ``simulate`` uses)."""

    def __init__(self, scenario: ScenarioLike, *, seed: int | None = None) -> None: ...
    def next_error(self, eps: float) -> FloatArray:
        """e_k = eps · ẽ_k."""
    def next_normalized(self) -> FloatArray:
        """ẽ_k, with ‖ẽ_k‖ <= 1."""

class Disturbance:
    """The process-noise sampler of a scenario (w_k uniform in W)."""

    def __init__(self, scenario: ScenarioLike, *, seed: int | None = None) -> None: ...
    def sample(self) -> FloatArray: ...

class Plant:
    """The true plant of eq. (2), discretized for every mode's delay."""

    def __init__(self, scenario: ScenarioLike) -> None: ...
    def step(self, mode: int, x: ArrayLike, u_prev: ArrayLike, u: ArrayLike, w: ArrayLike) -> FloatArray:
        """x_{k+1} = A x + B1(δ) u_prev + B2(δ) u + w, δ of ``mode``."""
    @property
    def a(self) -> FloatArray: ...
    def b1(self, mode: int) -> FloatArray: ...
    def b2(self, mode: int) -> FloatArray: ...

class Trace:
    """The result of :func:`simulate`; ``str(trace)`` is the comparison
    table ``rmpc simulate`` prints (one row per controller), from the same
    code."""

    @property
    def scenario(self) -> Scenario: ...
    @property
    def controllers(self) -> list[str]:
        """``anytime`` then ``fixed-mode-<i>``."""
    @property
    def skipped(self) -> list[dict[str, str]]: ...
    @property
    def infeasible_start(self) -> list[str]: ...
    def csv(self) -> str:
        """The text of ``trace.csv``."""
    def columns(self) -> dict[str, npt.NDArray[Any]]:
        """The columns of ``trace.csv`` (empty cells are NaN)."""
    def to_pandas(self) -> Any:
        """The columns as a ``pandas.DataFrame``."""
    def run(self, controller: str = "anytime") -> dict[str, Any]:
        """``k``, ``mode``, ``x``, ``x_hat``, ``u``, ``cost``,
        ``estimation_cost``, ``feasible``, ``state_margin``,
        ``input_margin``, ``mode_costs``, ``step_time_us``, ``prepare_time_us``, ``qp_iterations``, ``x_final``,
        ``final_state_margin``."""
    def metrics(self) -> dict[str, Any]: ...
    def summary(self, *, timings: bool = True) -> dict[str, Any]:
        """The content of ``summary.json``."""
    def write(self, out_dir: str | os.PathLike[str]) -> tuple[os.PathLike[str], os.PathLike[str]]:
        """Writes ``summary.json`` and ``trace.csv``; returns their paths."""

def simulate(
    scenario: ScenarioLike,
    *,
    tables: Tables | None = None,
    baselines: bool = True,
    parallel: bool | Literal["sequential", "auto", "rayon"] = False,
    allow_infeasible_start: bool = False,
    progress: ProgressArg = None,
    cache_dir: str | os.PathLike[str] | None = None,
    shipped: bool = True,
) -> Trace:
    """What ``rmpc simulate`` runs: Algorithm 1 and every fixed-mode
    baseline on one build of the tables and one random stream."""

def campaign_run(
    file: str | os.PathLike[str],
    out: str | os.PathLike[str],
    *,
    shard: tuple[int, int] | None = None,
    jobs: int | None = None,
    figures: bool = True,
    cache_dir: str | os.PathLike[str] | None = None,
) -> int:
    """Runs a campaign file (or shard K of N) into ``out``; returns the
    number of runs done by this call."""

def campaign_merge(
    dirs: list[str | os.PathLike[str]],
    out: str | os.PathLike[str],
    *,
    figures: bool = True,
) -> int:
    """Merges shard folders of one campaign into ``out``; returns its runs."""
