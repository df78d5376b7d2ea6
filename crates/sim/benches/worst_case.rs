//! The worst step of Algorithm 1 over many closed loops (issue 21): per
//! step, the active-set iterations (summed over the modes) and the wall
//! time, over `RMPC_WC_LOOPS` closed loops (seeds 1, 2, …; default 100) of
//! `paper-scaled-cost` (N = 50), the same with N = 20, 100 and 200, and the braking cart
//! of `campaigns/braking.toml`, each with uniform and with vertex errors.
//! Tables are built once per scenario; every loop runs Algorithm 1 only,
//! primed at x0 as `rmpc simulate` does.
//!
//! Every loop runs `RMPC_WC_REPEATS` times (default 5; the loops are
//! deterministic, so the repeats take the same decisions) and a step's time
//! is the median of its repeats: a single sample's maximum on a shared
//! machine is the scheduler's (a preempted 20 µs step takes milliseconds),
//! not the algorithm's. Printed per case: the median, 99th percentile and
//! maximum of the iterations and of the step time, the ratio of the worst
//! step to the median step, the same ratio without step 0 (the first step
//! after `prime`, on a controller whose caches are cold), the median and
//! maximum of the preparation phase (`Controller::prepare`, after every
//! step, outside it), and where the slowest step fell (seed, k, and
//! whether it was a mode switch).
//!
//! Run with `cargo bench -p anytime-rmpc-sim --bench worst_case` (release;
//! `RMPC_WC_CASES=paper20,paper,paper100,paper200,braking` picks cases, `RMPC_WC_ERRORS=vertex`
//! one error model; `RMPC_WC_STEPS=FILE` writes every step as a CSV row:
//! case, errors, seed, k, mode (1-based), switch, iterations, step and
//! prepare µs, in the order of the callgrind profiles below).
//! For instruction counts that do not depend on the machine's noise, run
//! the bench binary under callgrind with collection on inside the step
//! only and one profile written after every step:
//!
//! ```text
//! RMPC_WC_REPEATS=1 RMPC_WC_LOOPS=10 RMPC_WC_CASES=paper \
//! valgrind --tool=callgrind --collect-atstart=no --dump-instr=no --dump-line=no \
//!   --toggle-collect='anytime::controller::Controller::step_timed_into' \
//!   --dump-after='anytime::controller::Controller::step_timed_into' \
//!   target/release/deps/worst_case-<hash> --bench
//! ```
//!
//! The `summary:` line of profile `callgrind.out.<pid>.<i>` is the
//! instruction count of step i (1-based, in the order: errors uniform then
//! vertex, seeds 1, 2, …, steps 0, 1, …). The preparation phase is outside
//! the toggled function and not counted.

use sim::Scenario;
use sim::closed_loop::ControllerId;
use sim::offline::SetStore;
use sim::scenario::EstimatorSpec;
use sim::{ControllerSpec, RunPlan};
use std::io::Write;
use std::path::Path;
use std::sync::Arc;

/// One step of one loop.
struct Sample {
    seed: u64,
    k: usize,
    switch: bool,
    iterations: u32,
    micros: f64,
    /// The preparation phase after the step (µs).
    prepare: f64,
    /// The mode chosen (0-based).
    mode: usize,
}

/// The nearest-rank percentile of a non-empty sorted sample.
fn nearest_rank<T: Copy>(sorted: &[T], pct: usize) -> T {
    sim::metrics::nearest_rank(sorted, pct).expect("a non-empty sample")
}

fn main() {
    let loops: u64 =
        std::env::var("RMPC_WC_LOOPS").ok().and_then(|s| s.parse().ok()).unwrap_or(100);
    let repeats: usize =
        std::env::var("RMPC_WC_REPEATS").ok().and_then(|s| s.parse().ok()).unwrap_or(5).max(1);
    let picked = |var: &str, id: &str| {
        std::env::var(var).map_or(true, |v| v.split(',').any(|c| c.trim() == id))
    };
    let braking = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../campaigns/braking.toml");
    let base = |name: &str| -> Scenario {
        match name {
            "braking" => Scenario::read_toml_file(&braking).expect("campaigns/braking.toml"),
            _ => Scenario::builtin("paper-scaled-cost").expect("built-in scenario"),
        }
    };
    let cases: [(&str, &str, &str, Option<usize>); 5] = [
        ("paper20", "paper-scaled-cost N=20", "paper", Some(20)),
        ("paper", "paper-scaled-cost", "paper", None),
        ("paper100", "paper-scaled-cost N=100", "paper", Some(100)),
        ("paper200", "paper-scaled-cost N=200", "paper", Some(200)),
        ("braking", "braking", "braking", None),
    ];
    let store = Arc::new(SetStore::standard(None));
    let mut steps_csv = std::env::var_os("RMPC_WC_STEPS").map(|path| {
        let mut f = std::io::BufWriter::new(std::fs::File::create(path).expect("RMPC_WC_STEPS"));
        writeln!(f, "case,errors,seed,k,mode,switch,iterations,step_us,prepare_us").expect("write");
        f
    });
    println!(
        "{:<34} {:>6} | {:>4} {:>4} {:>4} | {:>7} {:>7} {:>8} {:>7} {:>7} | {:>10} | slowest step",
        "case (loops)",
        "steps",
        "it50",
        "it99",
        "max",
        "p50 µs",
        "p99 µs",
        "max µs",
        "max/p50",
        "k>0",
        "prepare µs"
    );
    for (id, name, which, horizon) in cases {
        if !picked("RMPC_WC_CASES", id) {
            continue;
        }
        let mut s0 = base(which);
        if let Some(n) = horizon {
            s0.horizon = n;
        }
        let tables =
            Arc::new(sim::simulate::build_tables(&s0, Some(store.clone()), None).expect("tables"));
        for (ename, est) in
            [("uniform", EstimatorSpec::Uniform {}), ("vertex", EstimatorSpec::Vertex {})]
        {
            if !picked("RMPC_WC_ERRORS", ename) {
                continue;
            }
            let mut samples = Vec::new();
            for seed in 1..=loops {
                let mut s = s0.clone();
                s.seed = seed;
                s.estimator = est.clone();
                let plan = RunPlan::new(vec![ControllerSpec::anytime()]);
                let exp = s.prepare().expect("scenario");
                let runs: Vec<_> = (0..repeats)
                    .map(|_| {
                        let trace = exp.run(&tables, &plan).expect("closed loop");
                        trace.run(ControllerId::Anytime).expect("anytime run").clone()
                    })
                    .collect();
                let run = &runs[0];
                let mut prev = s.initial_mode_index();
                for (i, r) in run.records.iter().enumerate() {
                    let median = |f: &dyn Fn(&sim::closed_loop::StepRecord) -> f64| {
                        let mut t: Vec<f64> = runs.iter().map(|x| f(&x.records[i])).collect();
                        t.sort_by(f64::total_cmp);
                        t[t.len() / 2]
                    };
                    assert!(runs.iter().all(|x| x.records[i].mode == r.mode), "repeats agree");
                    samples.push(Sample {
                        seed,
                        k: r.k,
                        switch: r.mode != prev,
                        iterations: r.qp_iterations,
                        micros: median(&|x| x.step_time.as_secs_f64() * 1e6),
                        prepare: median(&|x| x.prepare_time.as_secs_f64() * 1e6),
                        mode: r.mode,
                    });
                    prev = r.mode;
                }
            }
            if let Some(f) = steps_csv.as_mut() {
                for s in &samples {
                    writeln!(
                        f,
                        "{id},{ename},{},{},{},{},{},{:.2},{:.2}",
                        s.seed,
                        s.k,
                        s.mode + 1,
                        s.switch,
                        s.iterations,
                        s.micros,
                        s.prepare
                    )
                    .expect("write");
                }
            }
            let mut it: Vec<u32> = samples.iter().map(|s| s.iterations).collect();
            it.sort_unstable();
            let mut t: Vec<f64> = samples.iter().map(|s| s.micros).collect();
            t.sort_by(f64::total_cmp);
            let worst = samples.iter().max_by(|a, b| a.micros.total_cmp(&b.micros)).expect("steps");
            let p50 = nearest_rank(&t, 50);
            let later = samples
                .iter()
                .filter(|s| s.k > 0)
                .map(|s| s.micros)
                .max_by(f64::total_cmp)
                .unwrap_or(0.0);
            // The preparation phases after the steps (each loop's last one
            // prepares a step that never comes).
            let mut prep: Vec<f64> = samples.iter().map(|s| s.prepare).collect();
            prep.sort_by(f64::total_cmp);
            let prep = match prep.last() {
                None => "-".to_string(),
                Some(max) => format!("{:.0} / {max:.0}", nearest_rank(&prep, 50)),
            };
            println!(
                "{:<34} {:>6} | {:>4} {:>4} {:>4} | {:>7.1} {:>7.1} {:>8.1} {:>6.1}x {:>6.1}x | {:>10} | seed {} k {}{} ({} iterations)",
                format!("{name}, {ename} ({loops})"),
                samples.len(),
                nearest_rank(&it, 50),
                nearest_rank(&it, 99),
                it[it.len() - 1],
                p50,
                nearest_rank(&t, 99),
                t[t.len() - 1],
                t[t.len() - 1] / p50,
                later / p50,
                prep,
                worst.seed,
                worst.k,
                if worst.switch { ", a mode switch" } else { "" },
                worst.iterations,
            );
        }
    }
}
