"""A closed loop driven from Python equals `simulate` bit for bit, and the
trace and summary equal the CLI's files."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

import anytime_rmpc as ar


def python_loop(s: ar.Scenario, tables: ar.Tables, fixed: int | None = None) -> dict:
    """The closed loop of `sim::closed_loop::run_closed_loop`, written in
    Python with the crate's estimator, disturbance and plant."""
    est, dist, plant = ar.Estimator(s), ar.Disturbance(s), ar.Plant(s)
    eps = [m["eps"] for m in s.modes]
    pen = [m["penalty"] for m in s.modes]
    ctrl = ar.Controller(tables, fixed_mode=fixed)
    ctrl.prime(s.x0)  # as `simulate` does, before the loop
    x, u_prev = s.x0, s.u_prev
    mode = fixed if fixed is not None else s.initial_mode
    out = {key: [] for key in ("mode", "x", "x_hat", "u", "cost", "estimation_cost", "feasible",
                               "qp_iterations")}
    q, r = s.q, s.r
    delays = [m["delay"] for m in s.modes]
    for _ in range(s.steps):
        x_hat = x + est.next_error(eps[mode - 1])
        u, nxt, info = ctrl.step(x_hat, latency=delays[mode - 1])  # on time
        ctrl.prepare()  # the preparation phase, as `simulate` runs it after every step
        feasible = u is not None
        if not feasible:
            u, nxt = u_prev, mode  # hold the input and the mode
        w = dist.sample()
        out["mode"].append(mode)
        out["x"].append(x)
        out["x_hat"].append(x_hat)
        out["u"].append(u)
        out["cost"].append(x @ q @ x + u @ r @ u)
        out["estimation_cost"].append(s.alpha * pen[mode - 1])
        out["feasible"].append(feasible)
        out["qp_iterations"].append(info.qp_iterations)
        x = plant.step(mode, x, u_prev, u, w)
        u_prev, mode = u, nxt
    res = {k: np.array(v) for k, v in out.items()}
    res["x_final"] = x
    return res


@pytest.mark.parametrize("controller", ["anytime", "fixed-mode-1", "fixed-mode-2", "fixed-mode-3"])
def test_python_loop_equals_simulate_bit_for_bit(scenario, tables, trace, cli_summary, controller):
    fixed = None if controller == "anytime" else int(controller.rsplit("-", 1)[1])
    py = python_loop(scenario, tables, fixed)
    rust = trace.run(controller)
    for key in ("mode", "x", "x_hat", "u", "feasible", "qp_iterations", "x_final"):
        assert np.array_equal(py[key], rust[key]), key
    assert np.array_equal(py["estimation_cost"], rust["estimation_cost"])
    np.testing.assert_allclose(py["cost"], rust["cost"], rtol=1e-13, atol=0)
    # The totals of the loop driven from Python, against the CLI's summary.
    cli = next(c for c in cli_summary["controllers"] if c["controller"] == controller)
    for key, mine in (("control_cost", py["cost"].sum()),
                      ("estimation_cost", py["estimation_cost"].sum()),
                      ("total_cost", py["cost"].sum() + py["estimation_cost"].sum())):
        assert abs(mine - cli[key]) <= 1e-12 * abs(cli[key]), (key, mine, cli[key])
    assert np.bincount(py["mode"], minlength=4)[1:].tolist() == cli["mode_histogram"]
    assert int((~py["feasible"]).sum()) == cli["infeasible_steps"] == 0


def test_summary_equals_the_cli_summary(trace, cli_summary):
    mine = trace.summary(timings=False)
    assert mine["generator"].startswith("anytime_rmpc ")
    assert set(mine) == set(cli_summary)
    for key in mine:
        if key not in ("generator", "controllers"):
            assert mine[key] == cli_summary[key], key
    assert [c["controller"] for c in mine["controllers"]] == trace.controllers == \
        [c["controller"] for c in cli_summary["controllers"]]
    for a, b in zip(mine["controllers"], cli_summary["controllers"]):
        timing = {k for k in b if k.startswith(("step_time_us", "qp_iterations"))}
        assert timing and set(b) - set(a) == timing
        for key, va in a.items():
            vb = b[key]
            if isinstance(va, float):
                assert abs(va - vb) <= 1e-12 * max(1.0, abs(vb)), (a["controller"], key, va, vb)
            else:
                assert va == vb, (a["controller"], key)
    timed = trace.summary()["controllers"][0]
    assert set(timed) == set(cli_summary["controllers"][0])
    assert all(timed[k] > 0 for k in timing)


def test_str_of_a_trace_is_the_table_the_cli_prints(trace, cli_out):
    # The same `sim::report::RunTable`; only the two step-time columns differ
    # between two runs.
    cli = (cli_out / "stdout.txt").read_text().splitlines()
    mine = str(trace).splitlines()
    assert mine[0].startswith("scenario ") and mine[1].split()[0] == "controller"
    assert len(mine) >= 2 + len(trace.controllers)
    for a, b in zip(mine, cli[: len(mine)], strict=True):
        if a.split()[0] in trace.controllers:
            assert a.split()[:-2] == b.split()[:-2]
        else:
            assert a == b


TIMED = ("step_time_us", "prepare_time_us")  # the only columns that differ between two runs


def without_timing(text: str) -> list[list[str]]:
    rows = [line.split(",") for line in text.splitlines()]
    keep = [j for j, c in enumerate(rows[0]) if c not in TIMED]
    assert len(keep) + len(TIMED) == len(rows[0])
    return [[r[j] for j in keep] for r in rows]


def test_trace_columns_equal_the_cli_trace_csv(trace, cli_out, tmp_path):
    text = (cli_out / "trace.csv").read_text()
    assert without_timing(trace.csv()) == without_timing(text)
    header = text.splitlines()[0].split(",")
    cols = trace.columns()
    assert list(cols) == header
    df = trace.to_pandas()
    # Text columns are text ("" for none) in the typed columns; pandas reads
    # an empty text cell as NaN.
    text_cols = ["controller", "faults", "estimate_fault"]
    ref = pd.read_csv(cli_out / "trace.csv", dtype={c: str for c in text_cols}, keep_default_na=False,
                      na_values={c: [""] for c in header if c.startswith("J_")})
    assert (df["step_time_us"] > 0).all() and (df["prepare_time_us"] >= 0).all()
    pd.testing.assert_frame_equal(df.drop(columns=list(TIMED)), ref.drop(columns=list(TIMED)), check_exact=True)
    assert df["mode"].dtype == np.int64 and df["feasible"].dtype == bool
    assert cols["faults"].dtype == object and set(cols["faults"]) == {""}
    run = trace.run("anytime")
    sel = cols["controller"] == "anytime"
    assert np.array_equal(cols["x_px"][sel], run["x"][:, 0])
    assert np.array_equal(cols["mode"][sel], run["mode"])
    sj, tc = trace.write(tmp_path / "out")
    assert without_timing(tc.read_text()) == without_timing(text)
    assert json.loads(sj.read_text())["controllers"][0]["total_cost"] == \
        trace.summary()["controllers"][0]["total_cost"]


RUN_KEYS = ["k", "mode", "x", "x_hat", "u", "cost", "estimation_cost", "feasible", "state_margin",
            "input_margin", "step_time_us", "prepare_time_us", "qp_iterations", "mode_costs",
            "x_final", "final_state_margin"]
# The families of trace.csv that `run()` gives as one matrix, by its key.
RUN_FAMILIES = {"x": "x", "x_hat": "xhat", "u": "u", "mode_costs": "J"}


def test_run_is_the_columns_of_one_controller(trace, scenario):
    """`Trace.run` has the keys it always had, and each is the same values as
    the columns of that controller's rows (a family of `trace.csv` as one
    matrix), from the same declaration of the columns."""
    cols = trace.columns()
    for controller in trace.controllers:
        run = trace.run(controller)
        assert sorted(run) == sorted(RUN_KEYS)
        sel = cols["controller"] == controller
        for key, value in run.items():
            if key in RUN_FAMILIES:
                # Named by the plant's names (the scenario declares them), the
                # modes numbered from 1.
                labels = {"x": scenario.states, "x_hat": scenario.states, "u": scenario.inputs,
                          "mode_costs": [str(k + 1) for k in range(len(scenario.modes))]}[key]
                members = [f"{RUN_FAMILIES[key]}_{label}" for label in labels]
                assert all(m in cols for m in members), (key, members)
                assert value.shape == (sel.sum(), len(members)), key
                for j, name in enumerate(members):
                    assert np.array_equal(value[:, j], cols[name][sel], equal_nan=True), (key, name)
            elif key in cols:
                assert value.dtype == cols[key].dtype, key
                assert np.array_equal(value, cols[key][sel], equal_nan=True), key
        assert run["x_hat"].shape[1] == scenario.n and run["mode_costs"].shape[1] == len(scenario.modes)
        assert run["mode"].dtype == np.int64 and run["feasible"].dtype == bool


def test_estimator_and_disturbance_streams(scenario):
    a, b = ar.Estimator(scenario), ar.Estimator(scenario)
    e1, e2 = a.next_error(0.5), b.next_normalized()
    assert np.array_equal(e1, 0.5 * e2)
    assert np.max(np.abs(e2)) <= 1.0  # the ∞-norm ball of the scenario
    assert not np.array_equal(ar.Estimator(scenario, seed=2).next_normalized(), e2)
    w = ar.Disturbance(scenario).sample()
    assert w.shape == (scenario.n,)
    with pytest.raises(ValueError, match="eps must be finite"):
        a.next_error(float("nan"))


def test_parallel_solves_give_the_same_runs(tables, scenario):
    s = scenario.replace(steps=40)
    seq = ar.simulate(s, tables=tables)
    par = ar.simulate(s, tables=tables, parallel=True)
    assert seq.controllers == par.controllers
    for c in seq.controllers:
        for key in ("x", "u", "mode", "mode_costs"):
            assert np.array_equal(seq.run(c)[key], par.run(c)[key], equal_nan=True), (c, key)


def test_every_parallel_choice_gives_the_same_runs(tables, scenario):
    s = scenario.replace(steps=30)
    seq = ar.simulate(s, tables=tables, baselines=False)
    for how in ("auto", "rayon", "sequential"):
        other = ar.simulate(s, tables=tables, baselines=False, parallel=how)
        for key in ("x", "u", "mode", "mode_costs", "qp_iterations"):
            assert np.array_equal(seq.run()[key], other.run()[key], equal_nan=True), (how, key)
    with pytest.raises(ValueError, match="parallel: 'threads' is not one of"):
        ar.simulate(s, tables=tables, parallel="threads")


def test_an_auto_controller_says_what_it_measured(tables):
    assert ar.Controller(tables).calibration is None
    assert ar.Controller(tables, parallel="rayon").calibration is None
    c = ar.Controller(tables, parallel=True).calibration
    assert c["choice"] in ("sequential", "rayon")
    assert c["sequential_us"] > 0 and c["rayon_us"] > 0
    assert c["steps"] >= 1 and c["threads"] >= 1
    with pytest.raises(ValueError, match="parallel: 2 is not one of"):
        ar.Controller(tables, parallel=2)


def test_prepare_solves_the_mode_in_force_once_per_step(tables, scenario):
    c = ar.Controller(tables)
    assert c.prepare() == 0  # no plan yet
    c.prime(scenario.x0)
    run = ar.simulate(scenario.replace(steps=40), tables=tables, baselines=False).run()
    n_modes = len(scenario.modes)
    switches = 0
    for k in range(40):
        _, next_mode, info = c.step(run["x_hat"][k])
        switched = next_mode != info.current_mode
        switches += switched
        assert c.prepare() == n_modes, k  # every candidate of the mode in force
        assert c.prepare() == 0  # prepared once
    assert switches >= 1


def test_simulate_rejects_tables_of_another_scenario(tables, scenario):
    other = scenario.replace(horizon=20)
    with pytest.raises(ValueError, match="offline data"):
        ar.simulate(other, tables=tables)
    # Closed-loop settings may differ.
    t = ar.simulate(scenario.replace(seed=3, steps=20), tables=tables, baselines=False)
    assert t.controllers == ["anytime"] and len(t.run()["k"]) == 20


def test_an_infeasible_start_is_an_error_unless_allowed(tables, scenario):
    # x0 in S, but moving at 60 towards the wall y = 45 that |u_y| <= 10
    # cannot stop it from (as the CLI's reliability test).
    s = scenario.replace(x0=[30.0, 44.0, 0.0, 60.0], steps=5, estimator={"kind": "zero"})
    with pytest.raises(ar.InfeasibleStartError, match="infeasible") as info:
        ar.simulate(s, tables=tables, baselines=False)
    assert info.value.mode in (1, 2, 3) and isinstance(info.value, ar.RmpcError)
    t = ar.simulate(s, tables=tables, baselines=False, allow_infeasible_start=True)
    assert t.infeasible_start == ["anytime"]
    assert t.summary()["status"] == "infeasible-start"
