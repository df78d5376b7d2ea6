//! Criterion benchmarks of the dual active-set backend of the `mpc` crate.
//!
//! The pair (mode 1, mode 3) of the tests' case-study configuration
//! (`paper-scaled` modes, N = 50, terminal set = the constraint set, so
//! n = 102 variables and r = 714 rows), solved along a 60-step closed loop
//! with bounded noise:
//! - `mpc/dual/first_solve`: a new solver (its own set-up) and its first
//!   solve;
//! - `mpc/dual/{warm,cold}`: a solve from the previous working set / from
//!   the empty one;
//! - `mpc/dual/setup`: `DualSetup::for_condensed`;
//! - `mpc/dual/first_solve_shared`: a new workspace on an existing shared
//!   set-up, and its first solve.
//! - `mpc/dual/layout/{staged,dense}/N={10,20,50,100}`: the two layouts of
//!   the rows ([`DualSetup::for_condensed`], [`DualSetup::for_condensed_dense`])
//!   on the same pair at four horizons, warm solves along the closed loop
//!   of that horizon; the set-up and workspace bytes of each are printed
//!   (`layout N=.. staged|dense: setup .. B, workspace .. B`).
//!
//! Run with `cargo bench -p mpc --bench dual`.

use criterion::{Criterion, criterion_group, criterion_main};
use faer::{Col, col};
use mpc::*;
use std::hint::black_box;

#[allow(dead_code)]
#[path = "../tests/it/common.rs"]
mod common;

/// The states (x̂, u_prev) a closed loop visits.
type States = Vec<(Col<f64>, Col<f64>)>;

/// The states (x̂, u_prev) of a closed loop of the pair's QP with noise.
fn closed_loop(qp: &CondensedQp, first: &ModeData, cfg: &RmpcConfig) -> States {
    let mut s = DualActiveSet::for_condensed(qp, DualSettings::default()).unwrap();
    let mut ws = QpWorkspace::new(qp);
    let d = cfg.plant.delayed(cfg.period, common::PAPER_SCALED[2].0).unwrap();
    let (mut x, mut u) = (col![40.0, 30.0, -3.0, 2.0], col![0.0, 0.0]);
    let mut g = common::Lcg(5);
    let mut out = Vec::new();
    for _ in 0..60 {
        let o = qp.solve_into(&mut s, x.as_ref(), u.as_ref(), first.eps(), &mut ws);
        assert_eq!(o.status, QpStatus::Solved);
        out.push((x.clone(), u.clone()));
        let un = Col::from_fn(2, |i| ws.u[i]);
        let w = Col::from_fn(4, |_| 0.05 * g.next_f64());
        x = &d.a * &x + &d.b1 * &u + &d.b2 * &un + w;
        u = un;
    }
    out
}

/// The bench's pair (mode 1, mode 3) at horizon `horizon`: the first mode's
/// data, the condensed QP and the states of its closed loop.
fn pair(horizon: usize) -> (ModeData, CondensedQp, States) {
    let mut cfg =
        common::case_study(horizon, TerminalChoice::Given(common::case_study_constraints()));
    cfg.terminal.verify = false;
    let mut modes: Vec<ModeData> = common::PAPER_SCALED
        .iter()
        .map(|&(d, e)| {
            ModeData::build(&cfg, d, e, None, &mut |_| std::ops::ControlFlow::Continue(())).unwrap()
        })
        .collect();
    let qp = CondensedQp::build(&modes[0], &modes[2], &cfg).unwrap();
    let params = closed_loop(&qp, &modes[0], &cfg);
    (modes.swap_remove(0), qp, params)
}

fn dual_benches(c: &mut Criterion) {
    let (first, qp, params) = pair(50);
    let first = &first;
    let eps = first.eps();
    let mut ws = QpWorkspace::new(&qp);
    c.bench_function("mpc/dual/first_solve", |b| {
        b.iter(|| {
            let mut s = DualActiveSet::for_condensed(&qp, DualSettings::default()).unwrap();
            let p = &params[0];
            qp.solve_into(&mut s, black_box(p.0.as_ref()), p.1.as_ref(), eps, &mut ws)
        })
    });
    let mut warm = DualActiveSet::for_condensed(&qp, DualSettings::default()).unwrap();
    for p in &params {
        qp.solve_into(&mut warm, p.0.as_ref(), p.1.as_ref(), eps, &mut ws);
    }
    let mut k = 0;
    c.bench_function("mpc/dual/warm", |b| {
        b.iter(|| {
            k += 1;
            let p = &params[k % params.len()];
            qp.solve_into(&mut warm, black_box(p.0.as_ref()), p.1.as_ref(), eps, &mut ws)
        })
    });
    let mut k = 0;
    c.bench_function("mpc/dual/cold", |b| {
        b.iter(|| {
            k += 1;
            warm.clear_working_set();
            let p = &params[k % params.len()];
            qp.solve_into(&mut warm, black_box(p.0.as_ref()), p.1.as_ref(), eps, &mut ws)
        })
    });
    // BEGIN shared set-up
    {
        c.bench_function("mpc/dual/setup", |b| {
            b.iter(|| DualSetup::for_condensed(black_box(&qp)).unwrap())
        });
        let setup = DualSetup::for_condensed(&qp).unwrap();
        c.bench_function("mpc/dual/first_solve_shared", |b| {
            b.iter(|| {
                let mut s = DualActiveSet::from_setup(setup.clone(), DualSettings::default());
                let p = &params[0];
                qp.solve_into(&mut s, black_box(p.0.as_ref()), p.1.as_ref(), eps, &mut ws)
            })
        });
    }
    // END shared set-up
}

/// A way to build the set-up of a condensed QP.
type SetupOf = fn(&CondensedQp) -> Result<std::sync::Arc<DualSetup>, DualSetupError>;

/// The two row layouts on the same problems: memory and warm-solve time.
fn layout_benches(c: &mut Criterion) {
    for horizon in [10, 20, 50, 100] {
        let (first, qp, params) = pair(horizon);
        let first = &first;
        let eps = first.eps();
        let mut ws = QpWorkspace::new(&qp);
        let layouts: [(&str, SetupOf); 2] =
            [("staged", DualSetup::for_condensed), ("dense", DualSetup::for_condensed_dense)];
        for (name, build) in layouts {
            let setup = build(&qp).unwrap();
            let mut s = DualActiveSet::from_setup(setup.clone(), DualSettings::default());
            for p in &params {
                let o = qp.solve_into(&mut s, p.0.as_ref(), p.1.as_ref(), eps, &mut ws);
                assert_eq!(o.status, QpStatus::Solved);
            }
            eprintln!(
                "layout N={horizon} {name}: rows {}, vars {}, setup {} B, workspace {} B",
                qp.nrows(),
                qp.nvars(),
                setup.heap_bytes(),
                s.workspace_bytes()
            );
            let mut k = 0;
            c.bench_function(&format!("mpc/dual/layout/{name}/N={horizon}"), |b| {
                b.iter(|| {
                    k += 1;
                    let p = &params[k % params.len()];
                    qp.solve_into(&mut s, black_box(p.0.as_ref()), p.1.as_ref(), eps, &mut ws)
                })
            });
        }
    }
}

criterion_group! {
    name = group;
    config = Criterion::default().sample_size(20);
    targets = dual_benches, layout_benches
}
criterion_main!(group);
