"""The cost of one `Controller.step` call from Python above the Rust step.

Drives the default scenario's closed loop from Python (as the tests do) and,
for every step, takes the wall time of the `ctrl.step(x_hat)` call
(`time.perf_counter_ns` around it) and the Rust step's own time
(`info.elapsed_us`, measured inside `anytime::Controller::step`). The
difference is what the binding adds: argument conversion, detaching from
and re-attaching to the interpreter, the controller lock, the output array,
the `StepInfo` and the result tuple. The cost of `perf_counter_ns` itself is
measured and subtracted. Prints medians over `--repeat` runs of the loop.

    python python/bench/step_overhead.py [--repeat 5]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

import anytime_rmpc as ar


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    s = ar.Scenario.builtin("paper-scaled-cost")
    tables = ar.build_tables(s)
    run = ar.simulate(s, tables=tables, baselines=False).run()
    x_hats = [np.ascontiguousarray(v) for v in run["x_hat"]]
    clock = []
    for _ in range(10000):
        a = time.perf_counter_ns()
        b = time.perf_counter_ns()
        clock.append(b - a)
    clock_ns = statistics.median(clock)
    over, wall, rust = [], [], []
    for _ in range(args.repeat):
        ctrl = ar.Controller(tables)
        for x_hat in x_hats:  # the run's own estimates: the same solves as `simulate`
            a = time.perf_counter_ns()
            u, nxt, info = ctrl.step(x_hat)
            b = time.perf_counter_ns()
            w = (b - a - clock_ns) / 1e3
            r = info.elapsed_us
            wall.append(w)
            rust.append(r)
            over.append(w - r)
    q = statistics.quantiles(over, n=20)
    print(f"steps: {len(over)} ({args.repeat} x {len(x_hats)}), perf_counter_ns cost {clock_ns:.0f} ns (subtracted)")
    print(f"Controller.step from Python: median {statistics.median(wall):.2f} us")
    print(f"Rust step (info.elapsed_us): median {statistics.median(rust):.2f} us")
    print(f"overhead per call:           median {statistics.median(over):.2f} us "
          f"(5th pct {q[0]:.2f}, 95th pct {q[-1]:.2f})")


if __name__ == "__main__":
    main()
