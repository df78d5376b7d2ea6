//! Sequential against parallel mode solves of one Algorithm 1 step, in the
//! same run (issue 21's matrix): the case study's plant (`testkit`: planar
//! double integrator, T = 0.02, 𝒵 = 𝒮 × 𝒰, LQR candidate gains, the
//! maximal RPI set of the LQR loop as terminal set), K ∈ {1, 2, 3, 4, 8}
//! modes × N ∈ {10, 50, 100}, dual active-set backend.
//!
//! Groups `step/K{k}/N{n}/{sequential,rayon}`: one step, replaying the
//! estimates that a sequential controller saw over a 60-step closed loop
//! from x0 = (30, 30, 0, 0) (errors within ε of the mode in force), the
//! controllers reset at the end of the replay. Both controllers decide the
//! same at every step (ties go to the lowest index), so they do the same
//! work. After the groups, a table prints the medians, the speed-up and
//! the ideal speed-up K / ⌈K / cores⌉, the share of it reached, and what
//! `Parallelism::Auto` chooses for the same tables (`Controller::calibrate`).
//!
//! Run with `cargo bench -p anytime-rmpc-anytime --bench anytime`; the
//! terminal sets are computed once per (N, mode) at start-up (about a
//! minute).

use anytime::{Controller, ControllerOptions, Mode, Parallelism, Step, Tables, TablesOptions};
use criterion::Criterion;
use faer::{Col, Mat};
use mpc::{ContinuousLti, Feedback, MemoryStore, RmpcConfig, TerminalChoice, TerminalOptions};
use polytope::{Norm, Point, Tol};
use std::hint::black_box;
use std::sync::Arc;
use std::time::Duration;
use testkit::Lcg;

const T: f64 = 0.02;

fn config(horizon: usize) -> RmpcConfig {
    let (a, b) = testkit::case_study::continuous();
    let mut fq = Mat::<f64>::zeros(6, 6);
    for i in 0..4 {
        fq[(i, i)] = 1.0;
    }
    RmpcConfig {
        plant: ContinuousLti::new(a, b).expect("the case-study plant").into(),
        period: T,
        constraints: testkit::case_study::constraints(),
        disturbance: Arc::new(Point::origin(4)),
        error_norm: Norm::Inf,
        q: Mat::identity(4, 4),
        r: Mat::from_fn(2, 2, |i, j| if i == j { 0.1 } else { 0.0 }),
        rate: Mat::zeros(2, 2),
        mixed: Default::default(),
        horizon,
        feedback: Feedback::Lqr {
            q: fq,
            r: Mat::from_fn(2, 2, |i, j| if i == j { 10.0 } else { 0.0 }),
        },
        terminal: TerminalOptions { choice: TerminalChoice::MaxRpiLqr, ..Default::default() },
        tol: Tol::DEFAULT,
    }
}

/// Eight modes from slow-and-accurate to fast-and-rough (δ from 0.9 T to
/// 0.1 T, ε from 0.001 to 0.012, π = δ / T); K modes are the first K.
fn modes(k: usize) -> Vec<Mode> {
    (0..k)
        .map(|i| {
            let delay = T * (0.9 - 0.1 * i as f64);
            Mode::new(delay, 0.001 + 0.0015 * i as f64, delay / T)
        })
        .collect()
}

/// The estimates a sequential Algorithm 1 sees over `steps` steps.
fn record(tables: &Arc<Tables>, steps: usize) -> Vec<Col<f64>> {
    let opts = ControllerOptions::default().with_alpha(100.0);
    let mut c = Controller::new(tables.clone(), opts).expect("controller");
    let mut rng = Lcg(5);
    let (mut x, mut u_prev) =
        (Col::from_fn(4, |i| if i < 2 { 30.0 } else { 0.0 }), Col::<f64>::zeros(2));
    let mut out = Step::empty();
    let mut seen = Vec::with_capacity(steps);
    for _ in 0..steps {
        let mode = c.current_mode();
        let eps = tables.modes()[mode].eps;
        let x_hat = Col::from_fn(4, |i| x[i] + eps * rng.uniform(-1.0, 1.0));
        c.step_into(x_hat.as_ref(), &mut out);
        seen.push(x_hat);
        let u = out.decision.input().unwrap_or(&u_prev).clone();
        let d = tables.mode_data(mode).expect("a surviving mode").delayed();
        x = &d.a * &x + &d.b1 * &u_prev + &d.b2 * &u;
        u_prev = u;
    }
    seen
}

fn main() {
    let store: Arc<dyn mpc::TerminalStore> = Arc::new(MemoryStore::default());
    let mut c = Criterion::default()
        .configure_from_args()
        .sample_size(20)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_secs(2));
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut rows = Vec::new();
    for n in [10, 50, 100] {
        let cfg = config(n);
        for k in [1, 2, 3, 4, 8] {
            let topts = TablesOptions::default().with_store(store.clone());
            let tables = Arc::new(Tables::build(&cfg, &modes(k), &topts).expect("tables"));
            let replay = record(&tables, 60);
            let mut medians = [0.0; 2];
            for (slot, par) in [Parallelism::Sequential, Parallelism::Rayon].into_iter().enumerate()
            {
                let opts = ControllerOptions::default().with_alpha(100.0).with_parallelism(par);
                let mut ctl = Controller::new(tables.clone(), opts).expect("controller");
                let mut out = Step::empty();
                let name =
                    format!("step/K{k}/N{n}/{}", if slot == 0 { "sequential" } else { "rayon" });
                let mut at = 0;
                c.bench_function(&name, |b| {
                    b.iter(|| {
                        if at == replay.len() {
                            at = 0;
                            ctl.reset(0, Col::<f64>::zeros(2).as_ref()).expect("reset");
                        }
                        ctl.step_into(black_box(replay[at].as_ref()), &mut out);
                        at += 1;
                    })
                });
                // A separate timing pass for the table: the median step.
                let mut times: Vec<f64> = (0..3 * replay.len())
                    .map(|i| {
                        if i % replay.len() == 0 {
                            ctl.reset(0, Col::<f64>::zeros(2).as_ref()).expect("reset");
                        }
                        let t0 = std::time::Instant::now();
                        ctl.step_into(replay[i % replay.len()].as_ref(), &mut out);
                        t0.elapsed().as_secs_f64() * 1e6
                    })
                    .collect();
                times.sort_by(f64::total_cmp);
                medians[slot] = times[times.len() / 2];
            }
            let ideal = k as f64 / k.div_ceil(cores) as f64;
            // What Parallelism::Auto chooses here (calibrated at the first
            // replayed estimate, as `prime` does at x0).
            let opts = ControllerOptions::default().with_alpha(100.0);
            let mut auto =
                Controller::new(tables.clone(), opts.with_parallelism(Parallelism::Auto))
                    .expect("controller");
            let cal = auto
                .calibrate(replay[0].as_ref(), anytime::CALIBRATION_STEPS)
                .expect("calibration");
            let choice = if cal.choice == Parallelism::Rayon { "rayon" } else { "sequential" };
            rows.push((k, n, medians[0], medians[1], ideal, choice));
        }
    }
    c.final_summary();
    println!(
        "\nK modes  N    sequential µs  rayon µs  speed-up  ideal ({cores} cores)  of ideal  Auto chooses"
    );
    for (k, n, s, r, ideal, choice) in rows {
        println!(
            "{k:>7} {n:>4} {s:>14.1} {r:>9.1} {:>9.2} {ideal:>7.2} {:>17.0} %  {choice}",
            s / r,
            100.0 * (s / r) / ideal
        );
    }
}
