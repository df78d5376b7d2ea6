//! How the offline tables scale with the horizon (issue 26's table):
//! `paper-scaled-cost` at N ∈ {20, 50, 100, 200} (`RMPC_SCALING_N=20,50`
//! picks horizons), with the shipped terminal sets. Printed per horizon:
//! the rows and variables of the largest pair, the memory of one pair
//! (the solver's set-up and one workspace, the "problem and workspace" of
//! a comparison with another solver, then the condensed QP's own data),
//! the tables file's size, and the build and load times (medians of
//! `RMPC_SCALING_REPEATS` runs, default 5).
//!
//! Run with `cargo bench -p anytime-rmpc-sim --bench scaling` (release).

use anytime::Tables;
use mpc::{DualActiveSet, DualSettings, DualSetup};
use sim::Scenario;
use sim::offline::SetStore;
use std::sync::Arc;
use std::time::Instant;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let horizons: Vec<usize> = std::env::var("RMPC_SCALING_N")
        .ok()
        .map(|s| s.split(',').filter_map(|x| x.trim().parse().ok()).collect())
        .unwrap_or_else(|| vec![20, 50, 100, 200]);
    let repeats: usize =
        std::env::var("RMPC_SCALING_REPEATS").ok().and_then(|s| s.parse().ok()).unwrap_or(5).max(1);
    let store: Arc<dyn mpc::TerminalStore> = Arc::new(SetStore::standard(None));
    let mib = |b: usize| b as f64 / 1048576.0;
    println!(
        "{:>4} {:>6} {:>5} | {:>10} {:>10} {:>10} | {:>9} {:>9} | {:>10} {:>9} {:>7}",
        "N",
        "rows",
        "vars",
        "setup MiB",
        "ws MiB",
        "qp MiB",
        "pair MiB",
        "file MiB",
        "build ms",
        "load ms",
        "ratio"
    );
    for n in horizons {
        let mut s = Scenario::builtin("paper-scaled-cost").expect("built-in scenario");
        s.horizon = n;
        let exp = s.prepare().expect("scenario");
        let mut builds = Vec::new();
        let mut tables = None;
        for _ in 0..repeats {
            let t0 = Instant::now();
            let t = exp.build_tables(Some(store.clone()), None).expect("tables");
            builds.push(t0.elapsed().as_secs_f64() * 1e3);
            tables = Some(t);
        }
        let tables = tables.expect("built");
        let bytes = tables.to_bytes().expect("bytes");
        let loads: Vec<f64> = (0..repeats)
            .map(|_| {
                let t0 = Instant::now();
                let t = Tables::from_bytes(&bytes, None).expect("load");
                let e = t0.elapsed().as_secs_f64() * 1e3;
                drop(t);
                e
            })
            .collect();
        // The largest pair (most rows).
        let k = tables.modes().len();
        let qp = (0..k)
            .flat_map(|c| (0..k).map(move |t| (c, t)))
            .filter_map(|(c, t)| tables.qp(c, t))
            .max_by_key(|qp| qp.nrows())
            .expect("a pair");
        let setup = DualSetup::for_condensed(qp).expect("set-up");
        let ws = DualActiveSet::from_setup(setup.clone(), DualSettings::default());
        let (sb, wb, qb) = (setup.heap_bytes(), ws.workspace_bytes(), qp.heap_bytes());
        let (b, l) = (median(builds), median(loads));
        println!(
            "{n:>4} {:>6} {:>5} | {:>10.3} {:>10.3} {:>10.3} | {:>9.3} {:>9.2} | {b:>10.1} {l:>9.2} {:>7.0}",
            qp.nrows(),
            qp.nvars(),
            mib(sb),
            mib(wb),
            mib(qb),
            mib(sb + wb),
            mib(bytes.len()),
            b / l,
        );
    }
}
