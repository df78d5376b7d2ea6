"""The exceptions of anytime_rmpc (raised by the Rust extension too)."""

from __future__ import annotations

__all__ = ["RmpcError", "ScenarioError", "OfflineError", "InfeasibleStartError"]


class RmpcError(Exception):
    """Base class of the errors specific to anytime_rmpc.

    Wrong shapes and values of arguments raise the builtin ``ValueError``;
    an invalid scenario raises :class:`ScenarioError` (both a ``ValueError``
    and an ``RmpcError``); failures of the offline computations raise
    :class:`OfflineError`.
    """


class ScenarioError(RmpcError, ValueError):
    """An invalid scenario: malformed TOML, an unknown or missing key, or a
    value that fails validation.

    The message is the one the ``rmpc`` command line prints, e.g.
    ``<scenario>: field `modes[1].eps`: -1 is outside [0, inf]``.

    Attributes:
        field: the field path (``"modes[1].eps"``: modes count from 1,
            other array indices from 0, as in the CLI) for a value that
            fails validation, else ``None``.
        reason: why that value is invalid, else ``None``.
        file: the scenario (or replay) file, if any.
    """

    def __init__(self, message: str, field: str | None = None,
                 reason: str | None = None, file: str | None = None) -> None:
        super().__init__(message)
        self.field = field
        self.reason = reason
        self.file = file


class OfflineError(RmpcError):
    """The offline tables could not be built.

    Attributes:
        exclusions: when every mode has an empty offline set, one dict per
            mode (``mode`` 1-based, ``stage``, ``cause``, ``message``); else
            an empty list.
    """

    def __init__(self, message: str, exclusions: list[dict] | None = None) -> None:
        super().__init__(message)
        self.exclusions = list(exclusions or [])


class InfeasibleStartError(RmpcError):
    """The first problem of Algorithm 1 is infeasible, so Theorem 2 gives no
    guarantee (``simulate(..., allow_infeasible_start=True)`` runs anyway).

    Attributes:
        mode: the mode (1-based) whose problem is closest to feasible; the
            message names its constraint that cannot be met.
    """

    def __init__(self, message: str, mode: int | None = None) -> None:
        super().__init__(message)
        self.mode = mode


for _cls in (RmpcError, ScenarioError, OfflineError, InfeasibleStartError):
    _cls.__module__ = "anytime_rmpc"
