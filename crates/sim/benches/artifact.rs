//! Loading the tables artifact against building the tables, in the same run
//! (`paper-scaled-cost`: 3 modes, N = 50, 9 mode pairs).
//!
//! Groups:
//! - `artifact/build/{no-cache,shipped-sets}`: `Experiment::build_tables`
//!   with every terminal set computed, and with the terminal sets read from
//!   the sets shipped in `sim` (as `rmpc simulate` and `rmpc build` do);
//! - `artifact/load`: `Tables::from_bytes` of the file's bytes already in
//!   memory (checksum, decoding, every consistency check);
//! - `artifact/save`: `Tables::to_bytes`.
//!
//! The file sizes are printed first. Run with
//! `cargo bench -p anytime-rmpc-sim --bench artifact`.

use anytime::Tables;
use criterion::Criterion;
use sim::Scenario;
use sim::offline::SetStore;
use std::hint::black_box;
use std::sync::Arc;
use std::time::Duration;

fn main() {
    let exp = Scenario::resolve("paper-scaled-cost", None).unwrap().prepare().unwrap();
    let store: Arc<dyn mpc::TerminalStore> = Arc::new(SetStore::standard(None));
    let full = exp.build_tables(Some(store.clone()), None).unwrap();
    let full_bytes = full.to_bytes().unwrap();
    println!(
        "artifact size (paper-scaled-cost): {} bytes ({:.1} MiB)",
        full_bytes.len(),
        full_bytes.len() as f64 / 1048576.0,
    );
    let mut c = Criterion::default()
        .configure_from_args()
        .sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(4));
    let mut g = c.benchmark_group("artifact");
    g.bench_function("build/no-cache", |b| {
        b.iter(|| black_box(exp.build_tables(None, None).unwrap()))
    });
    g.bench_function("build/shipped-sets", |b| {
        b.iter(|| black_box(exp.build_tables(Some(store.clone()), None).unwrap()))
    });
    g.bench_function("load", |b| {
        b.iter(|| black_box(Tables::from_bytes(&full_bytes, None).unwrap()))
    });
    g.bench_function("save", |b| b.iter(|| black_box(full.to_bytes().unwrap())));
    g.finish();
    c.final_summary();
}
