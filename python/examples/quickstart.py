"""Quickstart: the default run of `rmpc simulate`, from Python, plotted.

Builds the offline tables of the default scenario (paper-scaled-cost) with a
progress bar, runs Algorithm 1 and every fixed-mode baseline, prints the
comparison of `summary.json`, drives one step of the controller by hand, and
draws the paper's Fig. 3 and Fig. 6 (trajectory over the safe set, mode in
force) with matplotlib into quickstart.png.

    pip install ./python matplotlib tqdm   # or maturin develop in a venv
    python python/examples/quickstart.py [--out quickstart.png]
"""

from __future__ import annotations

import argparse
import itertools

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import anytime_rmpc as ar


def safe_polygon(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The vertices (in order) of {x : A x <= b} projected on (x_1, x_2):
    the pairwise intersections of the rows that bind on the first two
    coordinates only, kept when feasible (S of the case study has rows on
    (px, py) alone)."""
    rows = [(r[:2], c) for r, c in zip(a, b) if np.allclose(r[2:], 0.0)]
    pts = []
    for (r1, c1), (r2, c2) in itertools.combinations(rows, 2):
        m = np.array([r1, r2])
        if abs(np.linalg.det(m)) < 1e-12:
            continue
        p = np.linalg.solve(m, [c1, c2])
        if all(r @ p <= c + 1e-9 for r, c in rows):
            pts.append(p)
    pts = np.unique(np.round(pts, 12), axis=0)
    centre = pts.mean(axis=0)
    order = np.argsort(np.arctan2(pts[:, 1] - centre[1], pts[:, 0] - centre[0]))
    return pts[order]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default="quickstart.png")
    args = ap.parse_args()

    s = ar.Scenario.builtin("paper-scaled-cost")
    print(s)
    try:
        from tqdm import tqdm

        bar = tqdm(desc="offline tables", unit="mode")
    except ImportError:  # the progress bar is optional
        bar = None
    tables = ar.build_tables(s, progress=bar)
    if bar is not None:
        bar.close()

    # One step by hand, as in your own loop: estimate in, input and next mode out.
    ctrl = ar.Controller(tables)
    u, next_mode, info = ctrl.step(s.x0)
    print(f"first step from x0: u = {u}, next mode {next_mode}, "
          f"{info.elapsed_us:.0f} µs in Rust, J* + απ per mode = {info.mode_costs}")

    # The default run of `rmpc simulate`.
    trace = ar.simulate(s, tables=tables)
    summary = trace.summary()
    print(f"{'controller':<14} {'total cost':>12} {'est. cost':>10} {'steps/mode':>14} {'infeasible':>10}")
    for c in summary["controllers"]:
        hist = "/".join(map(str, c["mode_histogram"]))
        print(f"{c['controller']:<14} {c['total_cost']:>12.1f} {c['estimation_cost']:>10.1f} "
              f"{hist:>14} {c['infeasible_steps']:>10}")

    fig, (ax, axm) = plt.subplots(1, 2, figsize=(12, 5))
    poly = safe_polygon(*s.state_set())
    ax.fill(poly[:, 0], poly[:, 1], color="0.92", label="safe set S")
    for name in trace.controllers:
        run = trace.run(name)
        x = np.vstack([run["x"], run["x_final"]])
        style = {"lw": 2.0, "color": "C3"} if name == "anytime" else {"lw": 1.0, "ls": "--"}
        ax.plot(x[:, 0], x[:, 1], label=name, **style)
    run = trace.run("anytime")
    ax.plot(run["x_hat"][:, 0], run["x_hat"][:, 1], ".", ms=2, color="C3", alpha=0.4, label="estimates")
    ax.set(xlabel="$p_x$", ylabel="$p_y$", title="Trajectory (Fig. 3)")
    ax.legend(fontsize=8)
    axm.step(run["k"], run["mode"], where="post", color="C3")
    axm.set(xlabel="step k", ylabel="mode in force", yticks=[1, 2, 3], title="Modes of Algorithm 1 (Fig. 6)")
    fig.tight_layout()
    fig.savefig(args.out, dpi=120)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
