"""Shared fixtures: the default scenario, its tables, and a run of the CLI.

The CLI binary is ``$RMPC_BIN`` if set (``python/run-tests`` sets it), else
it is built with cargo (profile ci-test) from this checkout.
"""

from __future__ import annotations

import json
import os
import pathlib
import subprocess

import pytest

import anytime_rmpc as ar

REPO = pathlib.Path(__file__).resolve().parents[2]


def _rmpc_bin() -> pathlib.Path:
    env = os.environ.get("RMPC_BIN")
    if env:
        return pathlib.Path(env)
    subprocess.run(
        ["cargo", "test", "--workspace", "--profile", "ci-test", "--locked", "--no-run"],
        cwd=REPO, check=True,
    )
    target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    return target / "ci-test" / "rmpc"


@pytest.fixture(scope="session")
def rmpc() -> pathlib.Path:
    path = _rmpc_bin()
    assert path.is_file(), f"no rmpc binary at {path}"
    return path


def run_cli(rmpc: pathlib.Path, *args: str, cwd: pathlib.Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([str(rmpc), *args], capture_output=True, text=True, cwd=cwd)


@pytest.fixture(scope="session")
def scenario() -> ar.Scenario:
    return ar.Scenario.builtin("paper-scaled-cost")


@pytest.fixture(scope="session")
def tables(scenario) -> ar.Tables:
    return ar.build_tables(scenario)


@pytest.fixture(scope="session")
def trace(scenario, tables) -> ar.Trace:
    return ar.simulate(scenario, tables=tables)


@pytest.fixture(scope="session")
def cli_out(rmpc, tmp_path_factory) -> pathlib.Path:
    """`rmpc simulate` of the default scenario (shipped terminal sets, no cache)."""
    out = tmp_path_factory.mktemp("cli")
    p = run_cli(rmpc, "simulate", "--no-plots", "--no-cache", "-o", str(out))
    assert p.returncode == 0, p.stderr
    (out / "stdout.txt").write_text(p.stdout)
    return out


@pytest.fixture(scope="session")
def cli_summary(cli_out) -> dict:
    return json.loads((cli_out / "summary.json").read_text())
