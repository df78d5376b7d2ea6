//! Benchmarks of the online step on the case study (`paper-scaled-cost`:
//! 3 modes, N = 50), each next to clarabel measured in the same run.
//!
//! Groups:
//! - `online/qp/{dual,clarabel}/{warm,cold}`: one QP of the pair (mode 3,
//!   mode 3) along a recorded closed loop (warm: from the previous working
//!   set; cold: working set cleared before every solve);
//! - `online/step/{dual,clarabel}/{sequential,rayon}`: one Algorithm 1 step
//!   (3 QPs), replaying the recorded estimates of a closed loop;
//! - `online/closed_loop/dual/400`: a whole 400-step closed loop;
//! - `online/closed_loop_prepared/N{50,100}/400`: the same with the
//!   preparation phase after every step (`Controller::prepare`), at N = 50
//!   and N = 100;
//! - `online/fresh_loop/{fresh,primed}/400`: a whole 400-step closed loop
//!   from a freshly built controller, so step 0 and the first activation of
//!   every constraint row are included, without and with the solvers primed
//!   at x0 before the loop (`Controller::prime`, as `sim` does); the
//!   separate pass prints p50, p99 and the maximum step time over 20 fresh
//!   loops, and the median of step 0.
//!
//! After criterion's groups, the p50/p99 of the per-solve and per-step wall
//! times are printed from a separate timing pass (criterion reports means
//! and medians of batches, not tail latencies of single calls).

use anytime::{Backend, Controller, Parallelism, Step, Tables};
use criterion::Criterion;
use faer::Col;
use mpc::{
    ClarabelQp, CondensedQp, DualActiveSet, DualSettings, QpForm, QpSolver, QpWorkspace, WarmStart,
};
use sim::Scenario;
use sim::closed_loop::ControllerId;
use sim::offline::SetStore;
use sim::simulate::build_tables;
use sim::{ControllerSpec, RunPlan};
use std::hint::black_box;
use std::sync::Arc;
use std::time::{Duration, Instant};

struct Fixture {
    scenario: Scenario,
    tables: Arc<Tables>,
    modes: Vec<anytime::Mode>,
    /// (x̂_k, u_{k−1}, mode in force) along the reference closed loop.
    trace: Vec<(Col<f64>, Col<f64>, usize)>,
}

fn fixture() -> Fixture {
    let s = Scenario::builtin("paper-scaled-cost").expect("built-in scenario");
    let store = Arc::new(SetStore::standard(None));
    let tables = Arc::new(build_tables(&s, Some(store), None).expect("tables"));
    let plan = RunPlan::new(vec![ControllerSpec::anytime()]);
    let trace = s.prepare().expect("scenario").run(&tables, &plan).expect("reference closed loop");
    let run = trace.run(ControllerId::Anytime).expect("anytime run");
    let mut u_prev = Col::from_fn(s.u_prev.len(), |i| s.u_prev[i]);
    let mut rec = Vec::new();
    for r in &run.records {
        let x_hat = Col::from_fn(r.x_hat.len(), |i| r.x_hat[i]);
        rec.push((x_hat, u_prev.clone(), r.mode));
        u_prev = Col::from_fn(r.u.len(), |i| r.u[i]);
    }
    Fixture { modes: tables.modes().to_vec(), scenario: s, tables, trace: rec }
}

/// The controller options of scenario `s`, as every front derives them
/// ([`sim::Experiment::controller_options`]).
fn options(s: &Scenario, par: Parallelism) -> anytime::ControllerOptions {
    s.prepare().expect("scenario").controller_options(par)
}

fn controller(f: &Fixture, backend: Backend, par: Parallelism) -> Controller {
    let opts = options(&f.scenario, par).with_backend(backend);
    Controller::new(f.tables.clone(), opts).expect("controller")
}

fn clarabel() -> Backend {
    Backend::Clarabel { form: QpForm::ExplicitState, tol: None }
}

/// p50 and p99 of a sample of durations, in µs.
fn percentiles(mut v: Vec<Duration>) -> (f64, f64) {
    v.sort();
    let at = |q: f64| v[((v.len() as f64 - 1.0) * q).round() as usize].as_secs_f64() * 1e6;
    (at(0.5), at(0.99))
}

fn solve_one(
    qp: &CondensedQp,
    s: &mut dyn QpSolver,
    ws: &mut QpWorkspace,
    p: &(Col<f64>, Col<f64>, usize),
    eps: f64,
) {
    let o = qp.solve_into(s, p.0.as_ref(), p.1.as_ref(), eps, ws);
    black_box(o);
}

fn main() {
    let f = fixture();
    let mut c = Criterion::default().sample_size(30).configure_from_args();
    let last = f.modes.len() - 1;
    let eps = f.modes[last].eps;
    // The pair (last, last): the mode Algorithm 1 settles in.
    let owner = controller(&f, Backend::default(), Parallelism::Sequential);
    let qp = owner.tables().qp(last, last).expect("pair").clone();
    let params: Vec<_> = f.trace.iter().filter(|p| p.2 == last).cloned().collect();
    let mut report: Vec<(String, f64, f64)> = Vec::new();

    let make = |name: &str| -> Box<dyn QpSolver> {
        let dual = |warm_start| {
            let settings = DualSettings::default().with_warm_start(warm_start);
            Box::new(DualActiveSet::for_condensed(&qp, settings).unwrap())
        };
        match name {
            "dual" => dual(WarmStart::Previous),
            "dual-shifted" => dual(WarmStart::Shifted),
            _ => Box::new(ClarabelQp::new(&qp, QpForm::ExplicitState).unwrap()),
        }
    };
    for name in ["dual", "dual-shifted", "clarabel"] {
        let mut solver = make(name);
        let mut ws = QpWorkspace::new(&qp);
        // Warm up (caches and the working sets of a steady loop).
        for p in &params {
            solve_one(&qp, solver.as_mut(), &mut ws, p, eps);
        }
        let mut i = 0;
        c.bench_function(&format!("online/qp/{name}/warm"), |b| {
            b.iter(|| {
                solve_one(&qp, solver.as_mut(), &mut ws, &params[i % params.len()], eps);
                i += 1;
            })
        });
        let mut samples = Vec::new();
        for p in params.iter().cycle().take(2000) {
            let t = Instant::now();
            solve_one(&qp, solver.as_mut(), &mut ws, p, eps);
            samples.push(t.elapsed());
        }
        let (p50, p99) = percentiles(samples);
        report.push((format!("qp/{name}/warm"), p50, p99));
        if name == "dual" {
            let mut cold = DualActiveSet::for_condensed(&qp, DualSettings::default()).unwrap();
            for p in &params {
                solve_one(&qp, &mut cold, &mut ws, p, eps);
            }
            let mut i = 0;
            c.bench_function("online/qp/dual/cold", |b| {
                b.iter(|| {
                    cold.clear_working_set();
                    solve_one(&qp, &mut cold, &mut ws, &params[i % params.len()], eps);
                    i += 1;
                })
            });
            let mut samples = Vec::new();
            for p in params.iter().cycle().take(500) {
                cold.clear_working_set();
                let t = Instant::now();
                solve_one(&qp, &mut cold, &mut ws, p, eps);
                samples.push(t.elapsed());
            }
            let (p50, p99) = percentiles(samples);
            report.push(("qp/dual/cold".into(), p50, p99));
            // The very first solve of a fresh solver starts from an empty working set.
            let t = Instant::now();
            let mut fresh = DualActiveSet::for_condensed(&qp, DualSettings::default()).unwrap();
            solve_one(&qp, &mut fresh, &mut ws, &params[0], eps);
            let first = t.elapsed().as_secs_f64() * 1e6;
            report.push(("qp/dual/first-ever (incl. setup)".into(), first, first));
        }
    }

    // One Algorithm 1 step: replay the recorded estimates.
    for (bname, backend) in [("dual", Backend::default()), ("clarabel", clarabel())] {
        for (pname, par) in [("sequential", Parallelism::Sequential), ("rayon", Parallelism::Rayon)]
        {
            let mut ctrl = controller(&f, backend, par);
            let mut step = Step::empty();
            let replay = |ctrl: &mut Controller, step: &mut Step, k: usize| {
                let (x_hat, _, _) = &f.trace[k];
                ctrl.step_into(x_hat.as_ref(), step);
            };
            // Warm-up pass.
            ctrl.reset(f.scenario.initial_mode_index(), f.trace[0].1.as_ref()).unwrap();
            for k in 0..f.trace.len() {
                replay(&mut ctrl, &mut step, k);
            }
            ctrl.reset(f.scenario.initial_mode_index(), f.trace[0].1.as_ref()).unwrap();
            let mut k = 0;
            c.bench_function(&format!("online/step/{bname}/{pname}"), |b| {
                b.iter(|| {
                    if k == f.trace.len() {
                        k = 0;
                        ctrl.reset(f.scenario.initial_mode_index(), f.trace[0].1.as_ref()).unwrap();
                    }
                    replay(&mut ctrl, &mut step, k);
                    k += 1;
                })
            });
            let mut samples = Vec::new();
            let rounds = if bname == "dual" { 5 } else { 1 };
            for _ in 0..rounds {
                ctrl.reset(f.scenario.initial_mode_index(), f.trace[0].1.as_ref()).unwrap();
                for k in 0..f.trace.len() {
                    let t = Instant::now();
                    replay(&mut ctrl, &mut step, k);
                    samples.push(t.elapsed());
                }
            }
            let (p50, p99) = percentiles(samples);
            report.push((format!("step/{bname}/{pname}"), p50, p99));
        }
    }

    // A whole closed loop (controller already built; replayed estimates).
    let mut ctrl = controller(&f, Backend::default(), Parallelism::Sequential);
    let mut step = Step::empty();
    c.bench_function("online/closed_loop/dual/400", |b| {
        b.iter(|| {
            ctrl.reset(f.scenario.initial_mode_index(), f.trace[0].1.as_ref()).unwrap();
            for (x_hat, _, _) in &f.trace {
                ctrl.step_into(black_box(x_hat.as_ref()), &mut step);
            }
        })
    });
    // Whole loops with the preparation phase after every step (as `sim`
    // runs them: the total work, steps and preparations), at N = 50 and
    // N = 100 (the same scenario with `horizon = 100`).
    let mut long = f.scenario.clone();
    long.horizon = 100;
    let store = Arc::new(SetStore::standard(None));
    let long_tables = Arc::new(build_tables(&long, Some(store), None).expect("N = 100 tables"));
    let plan = RunPlan::new(vec![ControllerSpec::anytime()]);
    let long_trace =
        long.prepare().expect("scenario").run(&long_tables, &plan).expect("N = 100 closed loop");
    let long_run = long_trace.run(ControllerId::Anytime).expect("anytime run");
    let long_x: Vec<Col<f64>> =
        long_run.records.iter().map(|r| Col::from_fn(r.x_hat.len(), |i| r.x_hat[i])).collect();
    let short_x: Vec<Col<f64>> = f.trace.iter().map(|t| t.0.clone()).collect();
    for (n, s, tables, xs) in
        [(50, &f.scenario, &f.tables, &short_x), (100, &long, &long_tables, &long_x)]
    {
        let u0 = Col::from_fn(s.u_prev.len(), |i| s.u_prev[i]);
        let mut ctrl =
            Controller::new(tables.clone(), options(s, Parallelism::Sequential)).unwrap();
        c.bench_function(&format!("online/closed_loop_prepared/N{n}/400"), |b| {
            b.iter(|| {
                ctrl.reset(s.initial_mode_index(), u0.as_ref()).unwrap();
                for x_hat in xs {
                    ctrl.step_into(black_box(x_hat.as_ref()), &mut step);
                    ctrl.prepare();
                }
            })
        });
    }
    // Fresh controllers: the first step of a run is included.
    let cfg = f.scenario.rmpc_config().expect("config");
    let topts = anytime::TablesOptions::default().with_store(Arc::new(SetStore::standard(None)));
    let t0 = Instant::now();
    let pre = Arc::new(Tables::build(&cfg, &f.modes, &topts).expect("tables"));
    let build_time = t0.elapsed();
    let x0 = Col::from_fn(f.scenario.x0.len(), |i| f.scenario.x0[i]);
    let mut maxima: Vec<(String, f64, f64, f64, f64)> = Vec::new();
    for (gname, tables, primed) in [("fresh", &pre, false), ("primed", &pre, true)] {
        let fresh = || {
            let opts = options(&f.scenario, Parallelism::Sequential);
            let mut c = Controller::new(tables.clone(), opts).expect("controller");
            if primed {
                c.prime(x0.as_ref()).unwrap();
            }
            c
        };
        let mut step = Step::empty();
        c.bench_function(&format!("online/fresh_loop/{gname}/400"), |b| {
            b.iter(|| {
                let mut ctrl = fresh();
                for (x_hat, _, _) in &f.trace {
                    ctrl.step_into(black_box(x_hat.as_ref()), &mut step);
                }
            })
        });
        let mut samples = Vec::new();
        let mut first = Vec::new();
        for _ in 0..20 {
            let mut ctrl = fresh();
            for (k, (x_hat, _, _)) in f.trace.iter().enumerate() {
                let t = Instant::now();
                ctrl.step_into(x_hat.as_ref(), &mut step);
                let e = t.elapsed();
                if k == 0 {
                    first.push(e);
                }
                samples.push(e);
            }
        }
        let max = samples.iter().max().copied().unwrap_or_default().as_secs_f64() * 1e6;
        let (first50, _) = percentiles(first);
        let (p50, p99) = percentiles(samples);
        maxima.push((format!("fresh_loop/{gname}/step"), p50, p99, max, first50));
    }
    c.final_summary();
    println!("\nsteps of fresh 400-step closed loops (20 loops, separate pass):");
    println!(
        "{:<36} {:>10} {:>10} {:>10} {:>12}",
        "what", "p50 µs", "p99 µs", "max µs", "step 0 p50"
    );
    for (w, p50, p99, max, first) in maxima {
        println!("{w:<36} {p50:>10.1} {p99:>10.1} {max:>10.1} {first:>12.1}");
    }
    println!("tables build: {:.1} ms", build_time.as_secs_f64() * 1e3);
    println!("\nper-call wall time (separate pass):");
    println!("{:<36} {:>10} {:>10}", "what", "p50 µs", "p99 µs");
    for (w, p50, p99) in report {
        println!("{w:<36} {p50:>10.1} {p99:>10.1}");
    }
}
