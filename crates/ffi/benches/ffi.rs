//! The cost of the C ABI, in the same run as what it wraps
//! (`paper-scaled-cost`: 3 modes, N = 50, tables as `rmpc build` writes
//! them: the factors of every problem, no product of them).
//!
//! Groups:
//! - `ffi/step/{rust,abi}`: one step of Algorithm 1 (α = 100),
//!   `anytime::Controller::step_timed_into` into a reused `Step` against
//!   `rmpc_controller_step` (called from Rust through the extern function,
//!   with the costs buffer), each replaying the same 400 estimates of one
//!   closed loop, in a cycle (a reset to the initial mode every 400 steps);
//!   both controllers decide the same, bit for bit, so they do the same
//!   work, and the difference of the two is the ABI's overhead (checks,
//!   conversions, the panic guard, the last-error slot, the copies);
//! - `ffi/load_file/factors`: `rmpc_tables_load_file` of the tables
//!   file (read, checksum, decoding, every consistency check, the
//!   fingerprint), timed without the free;
//! - `ffi/load_buffer/factors`: `rmpc_tables_load_buffer` of the
//!   bytes in memory.
//!
//! Printed first: the file sizes, and a paired measurement of the step that
//! is robust to a shared machine's background load: 200 pairs of 400-step
//! episodes (Rust then ABI, or ABI then Rust, alternately), the mean step
//! of each episode, and the median of the per-pair differences (after
//! checking that both controllers apply the same inputs, bit for bit).
//! Run with `cargo bench -p anytime-rmpc-ffi --bench ffi`.

#[path = "../tests/common/mod.rs"]
mod common;

use std::hint::black_box;
use std::sync::Arc;
use std::time::{Duration, Instant};

use anytime::{Controller, ControllerOptions, Decision, Step, Tables};
use anytime_rmpc::*;
use common::{ControllerHandle, TablesHandle, empty_result};
use criterion::Criterion;
use faer::Col;
use sim::TablesFile;

/// The estimates (and their latencies) of one closed loop of Algorithm 1
/// with uniform normalized errors.
fn recorded_estimates(tables: &Arc<Tables>) -> Vec<([f64; 4], f64)> {
    let opts = ControllerOptions::default().with_alpha(common::ALPHA);
    let mut c = Controller::new(tables.clone(), opts).unwrap();
    let modes = tables.modes().to_vec();
    let plants: Vec<common::Plant> =
        modes.iter().map(|m| common::Plant::new(tables.config().period, m.delay)).collect();
    c.prime(Col::from_fn(4, |i| common::X0[i]).as_ref()).unwrap();
    let (mut x, mut u_prev) = (common::X0, [0.0; 2]);
    let mut step = Step::empty();
    let mut out = Vec::new();
    for r in common::replay(1, common::STEPS, 0.0, 0.0) {
        let common::Replay::OnTime(e) = r else { unreachable!() };
        let mode = c.current_mode();
        let x_hat: [f64; 4] = std::array::from_fn(|i| x[i] + modes[mode].eps * e[i]);
        let latency = modes[mode].delay;
        c.step_timed_into(Col::from_fn(4, |i| x_hat[i]).as_ref(), latency, &mut step);
        let Decision::Apply { input, .. } = &step.decision else { panic!("infeasible") };
        let u = [input[0], input[1]];
        out.push((x_hat, latency));
        x = plants[mode].step(&x, &u_prev, &u);
        u_prev = u;
    }
    out
}

fn main() {
    let full = common::tables();
    let dir = tempfile::tempdir().unwrap();
    let full_path = dir.path().join("tables.rmpc");
    full.save(&full_path).unwrap();
    let size = |p: &std::path::Path| std::fs::metadata(p).unwrap().len();
    println!(
        "tables file (paper-scaled-cost): {} bytes ({:.1} MiB)",
        size(&full_path),
        size(&full_path) as f64 / 1048576.0
    );
    let estimates = recorded_estimates(&full);
    let opts = ControllerOptions::default().with_alpha(common::ALPHA);
    // Both controllers on tables read from the same bytes (a build and a
    // load decide the same but lay out memory differently).
    let loaded = Arc::new(Tables::from_bytes(common::tables_bytes(), None).unwrap());
    let mut rust = Controller::new(loaded, opts).unwrap();
    let handle = TablesHandle::from_bytes(common::tables_bytes(), None).unwrap();
    let abi_opts =
        RmpcControllerOptions { alpha: common::ALPHA, ..rmpc_controller_options_default() };
    let mut abi = ControllerHandle::new(&handle, &abi_opts).unwrap();
    let x0 = Col::from_fn(4, |i| common::X0[i]);
    rust.prime(x0.as_ref()).unwrap();
    abi.prime(&common::X0).unwrap();
    let initial = rust.current_mode();
    let zero = Col::<f64>::zeros(2);

    paired(&estimates, &mut rust, &mut abi, initial);

    let mut c = Criterion::default()
        .configure_from_args()
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(5));
    let mut g = c.benchmark_group("ffi");
    let mut step = Step::empty();
    let mut k = 0;
    g.bench_function("step/rust", |b| {
        b.iter(|| {
            if k == estimates.len() {
                rust.reset(initial, zero.as_ref()).unwrap();
                k = 0;
            }
            let (x, latency) = &estimates[k];
            let x = faer::ColRef::from_slice(black_box(x).as_slice());
            rust.step_timed_into(x, *latency, &mut step);
            k += 1;
            black_box(&step.decision);
        })
    });
    let (mut u, mut costs, mut r) = ([0.0; 2], [0.0; 3], empty_result());
    let mut k = 0;
    g.bench_function("step/abi", |b| {
        b.iter(|| {
            if k == estimates.len() {
                abi.reset(initial as u32, None).unwrap();
                k = 0;
            }
            let (x, latency) = &estimates[k];
            let s = abi.step(black_box(x), *latency, &mut r, &mut u, &mut costs);
            k += 1;
            black_box((s, &u, &costs, &r));
        })
    });
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(8));
    {
        let (name, path) = ("factors", &full_path);
        g.bench_function(format!("load_file/{name}"), |b| {
            b.iter_custom(|iters| {
                let mut total = Duration::ZERO;
                for _ in 0..iters {
                    let start = Instant::now();
                    let t = TablesHandle::from_file(path, None).unwrap();
                    total += start.elapsed();
                    drop(black_box(t));
                }
                total
            })
        });
    }
    {
        let (name, bytes) = ("factors", common::tables_bytes());
        g.bench_function(format!("load_buffer/{name}"), |b| {
            b.iter_custom(|iters| {
                let mut total = Duration::ZERO;
                for _ in 0..iters {
                    let start = Instant::now();
                    let t = TablesHandle::from_bytes(bytes, None).unwrap();
                    total += start.elapsed();
                    drop(black_box(t));
                }
                total
            })
        });
    }
    g.finish();
    c.final_summary();
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 { v[n / 2] } else { 0.5 * (v[n / 2 - 1] + v[n / 2]) }
}

/// The paired, interleaved measurement of the module docs.
fn paired(
    estimates: &[([f64; 4], f64)],
    rust: &mut Controller,
    abi: &mut ControllerHandle,
    initial: usize,
) {
    let zero = Col::<f64>::zeros(2);
    let mut step = Step::empty();
    let (mut u, mut costs, mut r) = ([0.0; 2], [0.0; 3], empty_result());
    let mut episode_rust = |rust: &mut Controller, inputs: &mut Vec<u64>| {
        rust.reset(initial, zero.as_ref()).unwrap();
        inputs.clear();
        let start = Instant::now();
        for (x, latency) in estimates {
            let x = faer::ColRef::from_slice(black_box(x).as_slice());
            rust.step_timed_into(x, *latency, &mut step);
            if let Decision::Apply { input, .. } = &step.decision {
                inputs.push(input[0].to_bits());
            }
        }
        start.elapsed().as_secs_f64() / estimates.len() as f64
    };
    let mut episode_abi = |abi: &mut ControllerHandle, inputs: &mut Vec<u64>| {
        abi.reset(initial as u32, None).unwrap();
        inputs.clear();
        let start = Instant::now();
        for (x, latency) in estimates {
            let s = abi.step(black_box(x), *latency, &mut r, &mut u, &mut costs);
            if s == RmpcStatus::Ok {
                inputs.push(u[0].to_bits());
            }
        }
        start.elapsed().as_secs_f64() / estimates.len() as f64
    };
    let (mut a, mut b) = (Vec::new(), Vec::new());
    episode_rust(rust, &mut a);
    episode_abi(abi, &mut b);
    assert_eq!(a, b, "the two controllers do not apply the same inputs");
    let (mut ts_rust, mut ts_abi, mut diffs) = (Vec::new(), Vec::new(), Vec::new());
    for p in 0..200 {
        let (t_rust, t_abi) = if p % 2 == 0 {
            let t = episode_rust(rust, &mut a);
            (t, episode_abi(abi, &mut b))
        } else {
            let t = episode_abi(abi, &mut b);
            (episode_rust(rust, &mut a), t)
        };
        ts_rust.push(t_rust * 1e9);
        ts_abi.push(t_abi * 1e9);
        diffs.push((t_abi - t_rust) * 1e9);
    }
    let mut sorted = diffs.clone();
    sorted.sort_by(f64::total_cmp);
    println!(
        "paired episodes (200 x 2 x 400 steps): mean step, median over episodes: Rust {:.0} ns, \
         ABI {:.0} ns; ABI - Rust per pair: median {:.0} ns (quartiles {:.0} .. {:.0} ns)",
        median(&mut ts_rust),
        median(&mut ts_abi),
        median(&mut diffs),
        sorted[sorted.len() / 4],
        sorted[3 * sorted.len() / 4],
    );
}
