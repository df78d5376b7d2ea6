//! The online step allocates nothing after the first one.
//!
//! A counting global allocator needs a test binary of its own.

// A global allocator is unsafe by nature; nothing else in the workspace is.
#![allow(unsafe_code)]

use anytime::{Controller, Mode, Options, Parallelism, Step};
use faer::{Col, Mat, col, mat};
use mpc::{ContinuousLti, Feedback, RmpcConfig, TerminalChoice, TerminalOptions};
use polytope::{Norm, Point, Polytope};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

struct Counting;
static COUNT: AtomicUsize = AtomicUsize::new(0);
static ON: AtomicBool = AtomicBool::new(false);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        if ON.load(Ordering::Relaxed) {
            COUNT.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        if ON.load(Ordering::Relaxed) {
            COUNT.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.realloc(p, l, n) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn closed_loop_steps_do_not_allocate() {
    let plant = ContinuousLti::new(mat![[0.0, 1.0], [0.0, 0.0]], mat![[0.0], [1.0]]).unwrap();
    let z = Polytope::from_bounds(col![-5.0, -2.0, -1.0].as_ref(), col![5.0, 2.0, 1.0].as_ref())
        .unwrap();
    let cfg = RmpcConfig {
        plant,
        period: 0.1,
        constraints: z,
        disturbance: Arc::new(Point::origin(2)),
        error_norm: Norm::Inf,
        q: Mat::identity(2, 2),
        r: mat![[0.1]],
        horizon: 20,
        feedback: Feedback::Lqr {
            q: Mat::from_fn(3, 3, |i, j| if i == j && i < 2 { 1.0 } else { 0.0 }),
            r: mat![[1.0]],
        },
        terminal: TerminalOptions { choice: TerminalChoice::MaxRpiLqr, ..Default::default() },
    };
    let modes =
        [Mode::new(0.05, 0.005, 0.5), Mode::new(0.02, 0.01, 0.2), Mode::new(0.005, 0.02, 0.05)];
    let opts = Options { parallelism: Parallelism::Sequential, ..Default::default() };
    let mut c = Controller::new(&cfg, &modes, 1.0, 0, col![0.0].as_ref(), &opts).unwrap();
    // Plant matrices per mode, computed before counting.
    let plants: Vec<_> =
        modes.iter().map(|m| mpc::discretize(&cfg.plant, cfg.period, m.delay).unwrap()).collect();
    let mut x = col![2.5, 0.0];
    let mut x_next = Col::<f64>::zeros(2);
    let mut x_hat = Col::<f64>::zeros(2);
    let mut u_prev = Col::<f64>::zeros(1);
    let mut step = Step::empty();
    let mut seed = 3u64;
    let mut allocations_after_first = 0;
    for k in 0..60 {
        let mode = c.current_mode();
        let eps = modes[mode].eps;
        for i in 0..2 {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            x_hat[i] = x[i] + eps * ((seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0);
        }
        u_prev.copy_from(c.previous_input());
        COUNT.store(0, Ordering::Relaxed);
        ON.store(true, Ordering::Relaxed);
        c.step_into(x_hat.as_ref(), &mut step);
        ON.store(false, Ordering::Relaxed);
        if k > 0 {
            allocations_after_first += COUNT.load(Ordering::Relaxed);
        }
        assert!(matches!(step.decision, anytime::Decision::Apply { .. }), "step {k} infeasible");
        let d = &plants[mode];
        let u = c.previous_input();
        for i in 0..2 {
            let mut s = 0.0;
            for j in 0..2 {
                s += d.a[(i, j)] * x[j];
            }
            x_next[i] = s + d.b1[(i, 0)] * u_prev[0] + d.b2[(i, 0)] * u[0];
        }
        x.copy_from(&x_next);
    }
    assert_eq!(allocations_after_first, 0, "the online step allocated");
}
