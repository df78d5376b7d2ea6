"""Offline tables: progress, cancellation, the GIL, and the arrays against
the offline report of `rmpc sets --json`."""

from __future__ import annotations

import io
import signal
import threading
import time

import numpy as np
import pytest

import anytime_rmpc as ar
from conftest import run_cli


def test_progress_reaches_done_for_every_mode(scenario):
    events = []
    t = ar.build_tables(scenario, progress=events.append)
    assert t.n_modes == 3 and t.excluded == []
    assert sorted(e.mode for e in events if e.phase == "done") == [1, 2, 3]
    assert all(e.modes == 3 for e in events)
    assert {e.phase for e in events} <= {"setup", "terminal-cached", "terminal", "verifying", "done"}


def test_tqdm_bar_counts_the_modes(scenario):
    import tqdm

    sink = io.StringIO()
    bar = tqdm.tqdm(file=sink, mininterval=0)
    ar.build_tables(scenario, progress=bar)
    assert (bar.n, bar.total) == (3, 3)
    bar.close()
    assert "3/3" in sink.getvalue()


def test_an_exception_in_the_callback_cancels_and_propagates(scenario):
    class Stop(Exception):
        pass

    def cb(e):
        raise Stop(e.mode)

    with pytest.raises(Stop):
        ar.build_tables(scenario, progress=cb)
    with pytest.raises(TypeError, match="progress must be"):
        ar.build_tables(scenario, progress=42)


def test_the_interpreter_runs_other_threads_during_the_build(scenario):
    # Computing the terminal sets without the shipped ones takes seconds: a
    # second Python thread must make progress meanwhile; once it has, the
    # progress callback stops the build.
    ticks = []
    stop = threading.Event()

    def spin():
        while not stop.is_set():
            ticks.append(time.perf_counter())
            sum(range(2000))  # pure Python work, needs the interpreter

    class Enough(Exception):
        pass

    t0 = time.perf_counter()

    def cb(e):
        if sum(t > t0 for t in ticks) > 20:
            raise Enough
        assert time.perf_counter() - t0 < 60, "the other thread never ran"

    th = threading.Thread(target=spin)
    th.start()
    try:
        with pytest.raises(Enough):
            ar.build_tables(scenario.replace(horizon=20), shipped=False, progress=cb)
    finally:
        stop.set()
        th.join()


def test_ctrl_c_cancels_the_build(scenario):
    # Synchronized on events, not on time: the progress callback raises
    # SIGINT and waits until the main thread's handler has run (it sets
    # `seen`, then raises KeyboardInterrupt there). The main thread holds
    # the interpreter from the handler until it has cancelled the build, so
    # when the callback returns, the cancellation is in place.
    events = []
    seen = threading.Event()

    def handler(signum, frame):
        seen.set()
        raise KeyboardInterrupt

    def cb(e):
        events.append(e)
        if len(events) == 1:
            signal.raise_signal(signal.SIGINT)  # handled by the main thread
            assert seen.wait(timeout=600), "the main thread never saw the signal"

    old = signal.signal(signal.SIGINT, handler)
    try:
        with pytest.raises(KeyboardInterrupt):
            ar.build_tables(scenario.replace(horizon=20), shipped=False, progress=cb)
    finally:
        signal.signal(signal.SIGINT, old)
    assert seen.is_set()
    assert sum(e.phase == "done" for e in events) < 3


def test_arrays_equal_the_offline_report(tables, scenario):
    rep = tables.report()
    assert [m["status"] for m in rep["modes"]] == ["ready"] * 3
    assert np.array_equal(tables.modes, [[m["delay"], m["eps"], m["penalty"]] for m in scenario.modes])
    assert np.array_equal(tables.modes[:, :2], [[m["delay"], m["eps"]] for m in rep["modes"]])
    n, m, N = scenario.n, scenario.m, scenario.horizon
    for mode in (1, 2, 3):
        data = rep["modes"][mode - 1]["data"]
        k = tables.gain(mode)
        assert k.shape == (m, n + m)
        assert np.array_equal(k, np.array(data["gain"]))
        ks = tables.gains(mode)
        assert ks.shape == (N, m, n + m) and all(np.array_equal(g, k) for g in ks)  # LQR: one gain
        t = tables.tightening(mode)
        rows = t["Z_A"].shape[0]
        for key in "cdg":
            assert t[key].shape == (N + 1, rows)
            assert np.array_equal(t[key], np.array([st[key] for st in data["tightening"]]))
        c = tables.terminal_set(mode)
        assert c["facets"] == c["A"].shape[0] == data["terminal"]["facets"]
        assert c["A"].shape[1] == n + m
        assert np.allclose(np.linalg.norm(c["A"], axis=1), 1.0)
        assert np.all(c["b"] >= 0)  # contains the origin
        assert np.array_equal(t["terminal"]["A"], c["A"])
        mdl = tables.model(mode)
        plant = ar.Plant(scenario)
        assert np.array_equal(mdl["A"], plant.a)
        assert np.array_equal(mdl["B1"], plant.b1(mode)) and np.array_equal(mdl["B2"], plant.b2(mode))
        assert mdl["A_hat"].shape == (n + m, n + m)
    with pytest.raises(ValueError, match="mode 4 is outside 1..=3"):
        tables.gain(4)


def test_every_mode_excluded_is_an_offline_error_with_the_exclusions(scenario):
    d = scenario.to_dict()
    for md in d["modes"]:
        md["eps"] = 40.0  # no room left in S
    with pytest.raises(ar.OfflineError, match="every mode is excluded") as info:
        ar.build_tables(d)
    assert [x["mode"] for x in info.value.exclusions] == [1, 2, 3]
    assert all("is empty" in x["message"] for x in info.value.exclusions)
    assert isinstance(info.value, ar.RmpcError) and not isinstance(info.value, ValueError)


def _without_times(trace: ar.Trace) -> list[str]:
    lines = trace.csv().splitlines()
    timed = {i for i, c in enumerate(lines[0].split(",")) if c in ("step_time_us", "prepare_time_us")}
    assert len(timed) == 2
    return [",".join(c for i, c in enumerate(line.split(",")) if i not in timed) for line in lines]


def test_a_saved_and_loaded_tables_file_decides_bit_for_bit(tables, trace, scenario, tmp_path):
    path = tmp_path / "tables.rmpc"
    tables.save(path)
    loaded = ar.Tables.load(path, scenario)
    assert loaded.fingerprint == tables.fingerprint
    assert _without_times(ar.simulate(scenario, tables=loaded)) == _without_times(trace)


def test_a_file_of_rmpc_build_loads_in_python(rmpc, scenario, tables, trace, tmp_path):
    path = tmp_path / "built.rmpc"
    p = run_cli(rmpc, "build", "-o", str(path))
    assert p.returncode == 0, p.stderr
    assert tables.fingerprint in p.stdout
    loaded = ar.Tables.load(str(path), scenario)
    assert _without_times(ar.simulate(scenario, tables=loaded)) == _without_times(trace)


def test_a_damaged_or_foreign_tables_file_is_a_clear_error(tables, scenario, tmp_path):
    path = tmp_path / "robot.rmpc"
    tables.save(path)
    with pytest.raises(ar.OfflineError, match=r"robot\.rmpc.*another problem"):
        ar.Tables.load(path, ar.Scenario.builtin("paper"))
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 3])
    with pytest.raises(ar.OfflineError, match=r"robot\.rmpc.*truncated"):
        ar.Tables.load(path, scenario)
    flipped = bytearray(data)
    flipped[len(data) // 2] ^= 0x10
    path.write_bytes(bytes(flipped))
    with pytest.raises(ar.OfflineError, match=r"robot\.rmpc.*checksum mismatch"):
        ar.Tables.load(path, scenario)
    with pytest.raises(FileNotFoundError, match=r"missing\.rmpc"):
        ar.Tables.load(tmp_path / "missing.rmpc", scenario)
