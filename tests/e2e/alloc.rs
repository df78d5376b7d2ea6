//! The online step of Algorithm 1 on the case study allocates nothing after
//! its first call: a counting global allocator (which needs a test binary of
//! its own) watches every `Controller::step_into` of a 400-step closed loop
//! of `paper-scaled-cost` (3 modes, N = 50, dual active-set backend,
//! sequential mode solves), the timed region of every step of the closed
//! loop of `sim::Experiment` (what `step_time_us` measures) for Algorithm 1
//! and every fixed mode, with faults, and a soak of 10^5 steps in 250
//! episodes with resets allocates nothing after its first episode and does
//! not grow the heap. The tests take a lock: the counters are process-wide.

// A global allocator is unsafe by nature; outside the C ABI (`crates/ffi`)
// and its own allocation test, nothing else in the workspace is.
#![allow(unsafe_code)]

use anytime::{Controller, Decision, Parallelism, Step};
use faer::Col;
use sim::Scenario;
use sim::closed_loop::Stopwatch;
use sim::faults::{FaultRate, FaultsSpec};
use sim::offline::SetStore;
use sim::simulate::build_tables;
use sim::{ControllerSpec, RunPlan};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::Arc;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicIsize, AtomicUsize, Ordering};

struct Counting;
static COUNT: AtomicUsize = AtomicUsize::new(0);
static ON: AtomicBool = AtomicBool::new(false);
/// Live heap bytes of the process.
static LIVE: AtomicIsize = AtomicIsize::new(0);
static LOCK: Mutex<()> = Mutex::new(());

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        if ON.load(Ordering::Relaxed) {
            COUNT.fetch_add(1, Ordering::Relaxed);
        }
        LIVE.fetch_add(l.size() as isize, Ordering::Relaxed);
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        LIVE.fetch_sub(l.size() as isize, Ordering::Relaxed);
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        if ON.load(Ordering::Relaxed) {
            COUNT.fetch_add(1, Ordering::Relaxed);
        }
        LIVE.fetch_add(n as isize - l.size() as isize, Ordering::Relaxed);
        unsafe { System.realloc(p, l, n) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn case_study_steps_do_not_allocate() {
    let _one_at_a_time = LOCK.lock().unwrap_or_else(|e| e.into_inner());
    let s = Scenario::builtin("paper-scaled-cost").unwrap();
    let store = Arc::new(SetStore::standard(None));
    let u0 = Col::from_fn(s.u_prev.len(), |i| s.u_prev[i]);
    let tables = Arc::new(build_tables(&s, Some(store), None).unwrap());
    let mut c =
        Controller::new(tables, s.prepare().unwrap().controller_options(Parallelism::Sequential))
            .unwrap();
    let exp = s.prepare().unwrap();
    let plant = exp.plant().clone();
    let mut est = exp.estimator();
    // Every error is drawn before the loop so that only the controller runs
    // while allocations are counted.
    let eps: Vec<f64> = c.modes().iter().map(|m| m.eps).collect();
    let normalized: Vec<Col<f64>> = (0..s.steps).map(|_| est.next_normalized()).collect();
    let mut x = Col::from_fn(s.x0.len(), |i| s.x0[i]);
    let mut x_hat = Col::<f64>::zeros(x.nrows());
    let zero = Col::<f64>::zeros(x.nrows());
    let mut u_prev = u0.clone();
    let mut step = Step::empty();
    let mut counted = 0;
    for (k, e) in normalized.iter().enumerate() {
        let mode = c.current_mode();
        for i in 0..x.nrows() {
            x_hat[i] = x[i] + eps[mode] * e[i];
        }
        u_prev.copy_from(c.previous_input());
        COUNT.store(0, Ordering::Relaxed);
        ON.store(true, Ordering::Relaxed);
        c.step_into(x_hat.as_ref(), &mut step);
        ON.store(false, Ordering::Relaxed);
        if k > 0 {
            counted += COUNT.load(Ordering::Relaxed);
        }
        assert!(matches!(step.decision, Decision::Apply { .. }), "step {k} infeasible");
        assert!(!step.fallback, "step {k} fell back");
        x = plant.step(mode, x.as_ref(), u_prev.as_ref(), c.previous_input(), zero.as_ref());
    }
    assert_eq!(counted, 0, "the online step allocated {counted} times after the first step");
}

/// 10^5 controller steps: 250 episodes of 400 steps (each episode a reset
/// to the initial mode and input, with its own error draws, seeds 1..=250).
/// After the first episode no step and no reset allocates, and the heap is
/// where it was after the first episode (no growth).
#[test]
fn soak_of_100k_steps_allocates_nothing_and_does_not_grow() {
    let _one_at_a_time = LOCK.lock().unwrap_or_else(|e| e.into_inner());
    let mut s = Scenario::builtin("paper-scaled-cost").unwrap();
    let store = Arc::new(SetStore::standard(None));
    let u0 = Col::from_fn(s.u_prev.len(), |i| s.u_prev[i]);
    let tables = Arc::new(build_tables(&s, Some(store), None).unwrap());
    let mut c =
        Controller::new(tables, s.prepare().unwrap().controller_options(Parallelism::Sequential))
            .unwrap();
    let exp = s.prepare().unwrap();
    let plant = exp.plant().clone();
    let eps: Vec<f64> = c.modes().iter().map(|m| m.eps).collect();
    let n = s.x0.len();
    let zero = Col::<f64>::zeros(n);
    let mut x_hat = Col::<f64>::zeros(n);
    let mut u_prev = u0.clone();
    let mut step = Step::empty();
    let (episodes, steps) = (250usize, 400usize);
    let mut counted = 0;
    let mut total_steps = 0;
    let mut live_after_first = 0;
    for ep in 0..episodes {
        s.seed = ep as u64 + 1;
        let mut est = exp.estimator().with_seed(s.seed);
        let normalized: Vec<Col<f64>> = (0..steps).map(|_| est.next_normalized()).collect();
        let mut x = Col::from_fn(n, |i| s.x0[i]);
        COUNT.store(0, Ordering::Relaxed);
        ON.store(true, Ordering::Relaxed);
        c.reset(s.initial_mode_index(), u0.as_ref()).unwrap();
        ON.store(false, Ordering::Relaxed);
        for (k, e) in normalized.iter().enumerate() {
            let mode = c.current_mode();
            for i in 0..n {
                x_hat[i] = x[i] + eps[mode] * e[i];
            }
            u_prev.copy_from(c.previous_input());
            ON.store(true, Ordering::Relaxed);
            c.step_into(x_hat.as_ref(), &mut step);
            ON.store(false, Ordering::Relaxed);
            assert!(matches!(step.decision, Decision::Apply { .. }), "episode {ep} step {k}");
            x = plant.step(mode, x.as_ref(), u_prev.as_ref(), c.previous_input(), zero.as_ref());
            total_steps += 1;
        }
        if ep > 0 {
            counted += COUNT.load(Ordering::Relaxed);
        }
        drop((normalized, x, est));
        if ep == 0 {
            live_after_first = LIVE.load(Ordering::Relaxed);
        }
    }
    assert_eq!(total_steps, 100_000);
    assert_eq!(counted, 0, "steps and resets allocated {counted} times after the first episode");
    let growth = LIVE.load(Ordering::Relaxed) - live_after_first;
    // Less than 0.1 byte per step: a leak of one allocation per episode shows.
    assert!(growth < 10_000, "the heap grew by {growth} bytes over 99 600 steps");
}

/// Counts the allocations of each timed region: the counter runs from
/// `start` to `stop` only (the regions are pushed into room reserved
/// beforehand, outside the counted region).
struct CountingClock {
    regions: Vec<usize>,
    wall: sim::closed_loop::WallClock,
}

impl Stopwatch for CountingClock {
    fn start(&mut self) {
        self.wall.start();
        COUNT.store(0, Ordering::Relaxed);
        ON.store(true, Ordering::Relaxed);
    }
    fn stop(&mut self) -> std::time::Duration {
        ON.store(false, Ordering::Relaxed);
        self.regions.push(COUNT.load(Ordering::Relaxed));
        self.wall.stop()
    }
}

/// The closed loop of every front (`sim::Experiment::run_timed`, as
/// `rmpc simulate` and campaigns run it) allocates nothing inside the
/// regions it times (the step, and the preparation phase after it), for Algorithm 1 and every fixed mode, after the first
/// step: the loop steps the controller into a reused `Step` and records it
/// afterwards. With faults where the controller itself does not allocate:
/// errors beyond ε at random steps, and a missing estimate, a capped solve
/// and a late and a NaN estimate at step 0 (no plan yet, so no fallback;
/// the reused `Step` is then first filled at step 1).
/// The steps that follow the shifted plan of eq. (15) build it in new
/// buffers inside the controller (issue 21), and are not counted.
#[test]
fn closed_loop_timed_regions_do_not_allocate() {
    let _one_at_a_time = LOCK.lock().unwrap_or_else(|e| e.into_inner());
    let mut s = Scenario::builtin("paper-scaled-cost").unwrap();
    s.steps = 200;
    let at_start = || FaultRate { steps: vec![0], ..Default::default() };
    let mut cases = vec![FaultsSpec::default()];
    for k in 0..4 {
        let mut f = FaultsSpec {
            beyond_eps: FaultRate { probability: 0.2, factor: Some(1.5), ..Default::default() },
            ..Default::default()
        };
        match k {
            0 => f.missing = at_start(),
            1 => f.solver_cap = at_start(),
            2 => f.late = at_start(),
            _ => f.nan = at_start(),
        }
        cases.push(f);
    }
    let store = Arc::new(SetStore::standard(None));
    let tables = Arc::new(build_tables(&s, Some(store), None).unwrap());
    let mut checked = 0;
    for faults in cases {
        s.faults = faults;
        let exp = s.prepare().unwrap();
        let specs = std::iter::once(ControllerSpec::anytime())
            .chain((0..3).map(ControllerSpec::fixed_mode));
        for spec in specs {
            // Two timed regions per step: the step, then its preparation phase.
            let mut clock = CountingClock {
                regions: Vec::with_capacity(2 * s.steps),
                wall: Default::default(),
            };
            let plan = RunPlan::new(vec![spec]);
            let trace = exp.run_timed(&tables, &plan, &mut clock).unwrap();
            let [run] = &trace.runs[..] else {
                panic!("{spec:?} did not run");
            };
            assert_eq!(clock.regions.len(), 2 * s.steps);
            // The reused `Step` is filled the first time by the first step
            // that solves (step 0, or step 1 after a fault at step 0).
            let first = run.records.iter().position(|r| r.feasible && !r.fallback).unwrap();
            assert!(first <= 1, "{:?}: first solved step {first}", spec.id);
            for (k, (r, n)) in run.records.iter().zip(clock.regions.chunks(2)).enumerate() {
                if k > first && !r.fallback {
                    assert_eq!(
                        n,
                        [0, 0],
                        "{:?} step {k} ({}) allocated [step, prepare] times",
                        spec.id,
                        r.faults.label()
                    );
                    checked += 1;
                }
            }
        }
    }
    assert!(checked > 5 * 4 * 190, "only {checked} steps checked");
}
