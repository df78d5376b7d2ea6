//! The QPs of a closed loop, exported for an outside solver, and the time
//! our solver takes on exactly those QPs (the Rust half of
//! `bench/daqp/`, which compares them with the DAQP C solver).
//!
//! ```text
//! cargo run --release -p anytime-rmpc-sim --example export_qps -- \
//!     export --out FILE [--scenario NAME] [--horizon N] [--steps K]
//! cargo run --release -p anytime-rmpc-sim --example export_qps -- \
//!     time FILE [--reps R] [--pair P]
//! ```
//!
//! `bench/daqp/README.md` says what the comparison measures and how
//! `bench/daqp/run.sh` runs it.
//!
//! `export` builds the tables of a built-in scenario (default
//! `paper-scaled-cost`, its horizon overridden by `--horizon`), runs
//! Algorithm 1 in closed loop exactly as `rmpc simulate` does (primed at
//! $x_0$, sequential solves, the preparation phase after every step) and
//! records every QP the controller solves, in its order: the priming
//! solves, the solves of every step (all candidate modes of the mode in
//! force) and the solves of the preparation phase at the predicted next
//! state. For each it writes the QP in the form
//! $\min \tfrac12 U^\top H U + f^\top U$ s.t. $b_l \le A U \le b_u$
//! (DAQP's, with $b_l = -\infty$: every row is one-sided) together with
//! our solver's solution and iteration count. The QPs are replayed by our
//! solver before they are written, and the replay is checked bit for bit
//! against the controller's own solves of the loop (iterations and
//! solutions of every step), so the file holds the questions the
//! controller answered, warm starts included. Scenarios with `[faults]`
//! are refused (a capped or missing estimate changes what is solved).
//!
//! `time` rebuilds the tables, replays the file `R` times (default 5, each
//! from fresh solvers, as a new controller would) and times, per QP, what
//! the controller does for it: loading the seeded working set after a mode
//! switch if there is one, then `CondensedQp::solve_into` (the initial-state
//! check, the parametric update of the least-distance data from
//! $(\varepsilon_k, \bar z_0)$, the solve, the cost). A QP's time is the
//! median over the replays; printed are the median and 99th percentile
//! over the QPs of the steps (the timed ones of the loop) and over all
//! QPs. Run it in release. `--pair P` replays the QPs of the file's pair
//! `P` (0-based, in the file's order) alone, without the seeds of other
//! pairs: one problem with its data in cache.
//!
//! # File format (version 1, little endian)
//! ```text
//! magic "RMPCQP01"
//! u64 version, n, nz, nx, horizon, pairs, events, steps, len(name); name bytes
//! per pair:  u64 current, u64 target, u64 m, f64 H[n*n], f64 A[m*n], f64 blower[m]
//!            (row-major; m is the pair's number of rows)
//! per event: u64 kind (0 prime, 1 step, 2 prepare), u64 step, u64 pair,
//!            i64 seed pair (-1: none), i64 status (0 solved, 1 infeasible,
//!            2 rejected before the QP, 3 other), u64 iterations, f64 eps_k,
//!            f64 z0[nz], f64 f[n], f64 bupper[m], f64 x[n]    (m of its pair)
//! ```
//! An event with a seed pair starts from that pair's current working set
//! when it is not empty (the controller's warm start after a mode switch);
//! otherwise from the pair's own last working set.

use std::collections::HashMap;
use std::io::{BufWriter, Write};
use std::sync::Arc;
use std::time::Instant;

use anytime::{Controller, Decision, Parallelism, Step, Tables};
use faer::{Col, ColRef};
use mpc::{DualActiveSet, DualSettings, DualSetup, QpSolver, QpStatus, QpWorkspace};
use sim::Scenario;
use sim::closed_loop::{ControllerId, Policy, WallClock, run_closed_loop_with};
use sim::offline::SetStore;

const MAGIC: &[u8; 8] = b"RMPCQP01";
const VERSION: u64 = 1;

type Res<T> = Result<T, Box<dyn std::error::Error>>;

/// Why a QP was solved.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Prime = 0,
    Step = 1,
    Prepare = 2,
}

/// One QP solved by the controller.
#[derive(Debug, Clone)]
struct Event {
    kind: Kind,
    k: usize,
    current: usize,
    target: usize,
    /// The pair (previous current mode, same target) whose working set
    /// seeds this solve (a mode switch).
    seed: Option<(usize, usize)>,
    eps: f64,
    z0: Vec<f64>,
    /// What the controller's own solve gave (step solves only).
    loop_result: Option<(u32, Option<Vec<f64>>)>,
}

/// The plan the controller chose at its last deciding step.
struct PlanInfo {
    current: usize,
    mode: usize,
    z0: Vec<f64>,
    u: Vec<f64>,
}

/// Algorithm 1 in the loop, with a record of every QP it solves. The
/// rules for which problems a step, the preparation phase and a mode
/// switch touch are those of `anytime::Controller` (solve_step, prepare,
/// seed_row); the replay checks that the record matches the loop.
struct Recorder {
    ctrl: Controller,
    tables: Arc<Tables>,
    events: Vec<Event>,
    last_row: Option<usize>,
    plan: Option<PlanInfo>,
    k: usize,
}

impl Recorder {
    fn targets(&self) -> Vec<usize> {
        (0..self.tables.modes().len()).filter(|&t| self.tables.mode_data(t).is_some()).collect()
    }

    /// The events of solving row `row` at (x, u_prev), with the seeds of a
    /// row change since the last solved row.
    fn push_row(&mut self, kind: Kind, row: usize, x: ColRef<'_, f64>, u_prev: ColRef<'_, f64>) {
        let prev = self.last_row.filter(|&r| r != row);
        let eps = self.tables.modes()[row].eps;
        let z0: Vec<f64> = x.iter().chain(u_prev.iter()).copied().collect();
        for t in self.targets() {
            let seed = prev.filter(|&p| self.tables.qp(p, t).is_some()).map(|p| (p, t));
            self.events.push(Event {
                kind,
                k: self.k,
                current: row,
                target: t,
                seed,
                eps,
                z0: z0.clone(),
                loop_result: None,
            });
        }
        self.last_row = Some(row);
    }

    /// The priming solves of `Controller::prime` (every reachable row, the
    /// mode in force last).
    fn prime(&mut self, x0: ColRef<'_, f64>) -> Res<()> {
        self.ctrl.prime(x0)?;
        self.last_row = None;
        let n = self.tables.modes().len();
        let current = self.ctrl.current_mode();
        let u_prev = self.ctrl.previous_input().to_owned();
        for c in (0..n).map(|i| (current + 1 + i) % n) {
            if c == self.ctrl.initial_mode() || self.tables.mode_data(c).is_some() {
                // prime solves every row from its own working set (no seeds)
                // and leaves no row to carry working sets over from.
                self.last_row = None;
                self.push_row(Kind::Prime, c, x0, u_prev.as_ref());
            }
        }
        self.last_row = None;
        Ok(())
    }
}

impl Policy for Recorder {
    fn step_timed_into(&mut self, x_hat: ColRef<'_, f64>, latency: f64, out: &mut Step) {
        let current = self.ctrl.current_mode();
        let u_prev = self.ctrl.previous_input().to_owned();
        self.ctrl.step_timed_into(x_hat, latency, out);
        if !out.modes.is_empty() {
            let first = self.events.len();
            self.push_row(Kind::Step, current, x_hat, u_prev.as_ref());
            assert_eq!(self.events.len() - first, out.modes.len(), "one solve per candidate");
            for (e, o) in self.events[first..].iter_mut().zip(&out.modes) {
                assert_eq!(e.target, o.mode, "candidates in table order");
                let u = (o.status == QpStatus::Solved).then(|| {
                    let u = self.ctrl.last_inputs(current, o.mode).expect("a solved pair");
                    u.iter().copied().collect()
                });
                e.loop_result = Some((o.iterations, u));
            }
            if let (Decision::Apply { mode, .. }, false) = (&out.decision, out.fallback) {
                let u = self.ctrl.last_inputs(current, *mode).expect("the chosen pair");
                self.plan = Some(PlanInfo {
                    current,
                    mode: *mode,
                    z0: x_hat.iter().chain(u_prev.iter()).copied().collect(),
                    u: u.iter().copied().collect(),
                });
            }
        }
        self.k += 1;
    }

    fn step_missing_into(&mut self, out: &mut Step) {
        self.ctrl.step_missing_into(out);
        self.k += 1;
    }

    fn cap_next_step(&mut self) {
        panic!("solver faults are not supported by the export (no [faults] in the scenario)");
    }

    fn prepare(&mut self) {
        if self.ctrl.prepare() == 0 {
            return;
        }
        // x̄_{k+1|k} as Controller::prepare forms it: the first prediction
        // step of the plan, in the same order of operations.
        let plan = self.plan.as_ref().expect("prepare solved without a plan");
        let qp = self.tables.qp(plan.current, plan.mode).expect("the plan's pair");
        let [(a1, b1), _] = qp.models();
        let nx = qp.nx();
        let x = Col::from_fn(nx, |i| {
            let mut v = 0.0;
            for j in 0..plan.z0.len() {
                v += a1[(i, j)] * plan.z0[j];
            }
            for j in 0..b1.ncols() {
                v += b1[(i, j)] * plan.u[j];
            }
            v
        });
        let u_prev = self.ctrl.previous_input().to_owned();
        let row = self.ctrl.current_mode();
        // The record's step counter has moved past the step just taken.
        self.k -= 1;
        self.push_row(Kind::Prepare, row, x.as_ref(), u_prev.as_ref());
        self.k += 1;
    }
}

/// The pairs of the file, in a fixed order (current, then target).
fn pair_list(tables: &Tables) -> Vec<(usize, usize)> {
    let n = tables.modes().len();
    (0..n)
        .flat_map(|c| (0..n).map(move |t| (c, t)))
        .filter(|&(c, t)| tables.qp(c, t).is_some())
        .collect()
}

fn status_code(s: QpStatus) -> i64 {
    match s {
        QpStatus::Solved => 0,
        QpStatus::Infeasible => 1,
        QpStatus::InitialStateRejected { .. } => 2,
        _ => 3,
    }
}

/// What one replayed solve gave.
struct Replayed {
    status: QpStatus,
    iterations: u32,
    u: Vec<f64>,
    seconds: f64,
}

/// A replay of events on fresh solvers: one `DualActiveSet` per pair on the
/// shared set-up, as a new controller has.
struct Replay<'a> {
    tables: &'a Tables,
    pairs: Vec<(usize, usize)>,
    solvers: Vec<DualActiveSet>,
    ws: Vec<QpWorkspace>,
    seed: Vec<usize>,
}

impl<'a> Replay<'a> {
    fn new(tables: &'a Tables, pairs: &[(usize, usize)], setups: &[Arc<DualSetup>]) -> Self {
        let solvers = setups
            .iter()
            .map(|s| DualActiveSet::from_setup(s.clone(), DualSettings::default()))
            .collect();
        let ws = pairs.iter().map(|&(c, t)| QpWorkspace::new(tables.qp(c, t).unwrap())).collect();
        let nv = tables.config().plant.nu() * (tables.config().horizon + 1);
        Replay { tables, pairs: pairs.to_vec(), solvers, ws, seed: Vec::with_capacity(nv) }
    }

    /// Solves one event as `Pair::solve` of the controller does, timed.
    fn solve(&mut self, pair: usize, seed: Option<usize>, eps: f64, z0: &[f64]) -> Replayed {
        let (c, t) = self.pairs[pair];
        let qp = self.tables.qp(c, t).unwrap();
        let nx = qp.nx();
        let x = ColRef::from_slice(&z0[..nx]);
        let u_prev = ColRef::from_slice(&z0[nx..]);
        self.seed.clear();
        if let Some(s) = seed {
            self.seed.extend_from_slice(self.solvers[s].working_set());
        }
        let start = Instant::now();
        if !self.seed.is_empty() {
            self.solvers[pair].set_working_set(&self.seed);
        }
        let o = qp.solve_into(&mut self.solvers[pair], x, u_prev, eps, &mut self.ws[pair]);
        let seconds = start.elapsed().as_secs_f64();
        Replayed {
            status: o.status,
            iterations: o.iterations,
            u: self.ws[pair].u.iter().copied().collect(),
            seconds,
        }
    }
}

fn arg_value(args: &[String], name: &str) -> Option<String> {
    args.iter().position(|a| a == name).and_then(|i| args.get(i + 1).cloned())
}

fn build_tables(
    name: &str,
    horizon: Option<usize>,
    steps: Option<usize>,
) -> Res<(Scenario, Arc<Tables>)> {
    let mut s = Scenario::builtin(name)?;
    if let Some(n) = horizon {
        s.horizon = n;
    }
    if let Some(k) = steps {
        s.steps = k;
    }
    let store = Arc::new(SetStore::standard(None));
    let tables = Arc::new(s.prepare()?.build_tables(Some(store), None)?);
    Ok((s, tables))
}

fn put_u64(w: &mut impl Write, v: u64) -> std::io::Result<()> {
    w.write_all(&v.to_le_bytes())
}
fn put_i64(w: &mut impl Write, v: i64) -> std::io::Result<()> {
    w.write_all(&v.to_le_bytes())
}
fn put_f64s(w: &mut impl Write, v: impl IntoIterator<Item = f64>) -> std::io::Result<()> {
    for x in v {
        w.write_all(&x.to_le_bytes())?;
    }
    Ok(())
}

fn export(args: &[String]) -> Res<()> {
    let out = arg_value(args, "--out").ok_or("export needs --out FILE")?;
    let name = arg_value(args, "--scenario").unwrap_or_else(|| "paper-scaled-cost".into());
    let horizon = arg_value(args, "--horizon").map(|v| v.parse()).transpose()?;
    let steps = arg_value(args, "--steps").map(|v| v.parse()).transpose()?;
    let t0 = Instant::now();
    let (s, tables) = build_tables(&name, horizon, steps)?;
    eprintln!("tables of {name} (N = {}) built in {:.1} s", s.horizon, t0.elapsed().as_secs_f64());
    let exp = s.prepare()?;
    if !s.faults.is_empty() {
        return Err("the export does not support scenarios with [faults]".into());
    }
    // The run of Experiment::run for Algorithm 1, with a recorder around
    // the controller (sequential solves: the same QPs as on rayon's pool).
    let copts = exp.controller_options(Parallelism::Sequential);
    let ctrl = Controller::new(tables.clone(), copts)?;
    let mut setup = exp.setup().clone();
    setup.initial_mode = ctrl.initial_mode();
    let mut rec = Recorder {
        ctrl,
        tables: tables.clone(),
        events: Vec::new(),
        last_row: None,
        plan: None,
        k: 0,
    };
    rec.prime(setup.x0.as_ref())?;
    let (run, _) = run_closed_loop_with(
        &setup,
        ControllerId::Anytime,
        &mut rec,
        exp.estimator(),
        exp.disturbance(),
        &mut WallClock::default(),
        false,
    );
    let events = rec.events;
    let pairs = pair_list(&tables);
    let index: HashMap<(usize, usize), usize> =
        pairs.iter().enumerate().map(|(i, &p)| (p, i)).collect();
    let setups: Vec<Arc<DualSetup>> = pairs
        .iter()
        .map(|&(c, t)| DualSetup::for_condensed(tables.qp(c, t).unwrap()))
        .collect::<Result<_, _>>()?;
    // Replay on our solver and check it against the loop.
    let mut replay = Replay::new(&tables, &pairs, &setups);
    let mut results = Vec::with_capacity(events.len());
    let mut checked = 0;
    for e in &events {
        let p = index[&(e.current, e.target)];
        let r = replay.solve(p, e.seed.map(|s| index[&s]), e.eps, &e.z0);
        if let Some((iters, u)) = &e.loop_result {
            assert_eq!(
                r.iterations, *iters,
                "replay iterations differ from the loop's at step {}",
                e.k
            );
            if let Some(u) = u {
                assert!(
                    r.u.iter().zip(u).all(|(a, b)| a.to_bits() == b.to_bits()),
                    "replay solution differs from the loop's at step {}",
                    e.k
                );
            }
            checked += 1;
        }
        results.push(r);
    }
    let first = &tables.qp(pairs[0].0, pairs[0].1).unwrap();
    let (n, nz, nx) = (first.nvars(), first.nz(), first.nx());
    // The pairs differ in their number of rows (the terminal set is the
    // candidate mode's): m is given per pair.
    let rows: Vec<usize> = pairs.iter().map(|&(c, t)| tables.qp(c, t).unwrap().nrows()).collect();
    let file = std::fs::File::create(&out)?;
    let mut w = BufWriter::new(file);
    w.write_all(MAGIC)?;
    for v in [
        VERSION,
        n as u64,
        nz as u64,
        nx as u64,
        s.horizon as u64,
        pairs.len() as u64,
        events.len() as u64,
        run.records.len() as u64,
        name.len() as u64,
    ] {
        put_u64(&mut w, v)?;
    }
    w.write_all(name.as_bytes())?;
    for (&(c, t), &m) in pairs.iter().zip(&rows) {
        let qp = tables.qp(c, t).unwrap();
        put_u64(&mut w, c as u64)?;
        put_u64(&mut w, t as u64)?;
        put_u64(&mut w, m as u64)?;
        let h = qp.hessian();
        put_f64s(&mut w, (0..n).flat_map(|i| (0..n).map(move |j| h[(i, j)])))?;
        let a = qp.constraint_matrix();
        put_f64s(&mut w, (0..m).flat_map(|i| (0..n).map(|j| a[(i, j)]).collect::<Vec<_>>()))?;
        put_f64s(&mut w, std::iter::repeat_n(f64::NEG_INFINITY, m))?;
    }
    let mut counts = [0usize; 3];
    let mut statuses = [0usize; 4];
    for (e, r) in events.iter().zip(&results) {
        let qp = tables.qp(e.current, e.target).unwrap();
        let x = ColRef::from_slice(&e.z0[..nx]);
        let u_prev = ColRef::from_slice(&e.z0[nx..]);
        let f = qp.linear_term(x, u_prev);
        let h = qp.rhs(x, u_prev, e.eps);
        counts[e.kind as usize] += 1;
        let code = status_code(r.status);
        statuses[code as usize] += 1;
        put_u64(&mut w, e.kind as u64)?;
        put_u64(&mut w, e.k as u64)?;
        put_u64(&mut w, index[&(e.current, e.target)] as u64)?;
        put_i64(&mut w, e.seed.map_or(-1, |s| index[&s] as i64))?;
        put_i64(&mut w, code)?;
        put_u64(&mut w, u64::from(r.iterations))?;
        put_f64s(&mut w, [e.eps])?;
        put_f64s(&mut w, e.z0.iter().copied())?;
        put_f64s(&mut w, f.iter().copied())?;
        put_f64s(&mut w, h.iter().copied())?;
        let solved = r.status == QpStatus::Solved;
        put_f64s(&mut w, r.u.iter().map(|&v| if solved { v } else { 0.0 }))?;
    }
    w.flush()?;
    let seeded = events.iter().filter(|e| e.seed.is_some()).count();
    let (mmin, mmax) = (rows.iter().min().unwrap(), rows.iter().max().unwrap());
    println!(
        "{out}: {name} N = {}, n = {n}, m = {mmin}..{mmax}, {} pairs, {} steps; {} QPs ({} prime, {} step, {} prepare; {seeded} seeded by a mode switch); \
         solved {}, infeasible {}, rejected {}, other {}; replay = loop on all {checked} step QPs (iterations and solutions bit for bit)",
        s.horizon,
        pairs.len(),
        run.records.len(),
        events.len(),
        counts[0],
        counts[1],
        counts[2],
        statuses[0],
        statuses[1],
        statuses[2],
        statuses[3],
    );
    Ok(())
}

/// A little-endian reader over the bytes of a file.
struct Reader<'a> {
    b: &'a [u8],
    at: usize,
}

impl Reader<'_> {
    fn take(&mut self, n: usize) -> Res<&[u8]> {
        let s = self.b.get(self.at..self.at + n).ok_or("truncated file")?;
        self.at += n;
        Ok(s)
    }
    fn u64(&mut self) -> Res<u64> {
        Ok(u64::from_le_bytes(self.take(8)?.try_into()?))
    }
    fn i64(&mut self) -> Res<i64> {
        Ok(i64::from_le_bytes(self.take(8)?.try_into()?))
    }
    fn f64s(&mut self, n: usize) -> Res<Vec<f64>> {
        let s = self.take(8 * n)?;
        Ok(s.chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().unwrap())).collect())
    }
}

/// One event as the timing needs it.
struct Timed {
    kind: u64,
    pair: usize,
    seed: Option<usize>,
    status: i64,
    iterations: u64,
    eps: f64,
    z0: Vec<f64>,
    x: Vec<f64>,
}

fn percentiles(mut v: Vec<f64>) -> (f64, f64, f64) {
    v.sort_by(f64::total_cmp);
    let at = |q| sim::metrics::nearest_rank(&v, q).unwrap_or(f64::NAN);
    (at(50), at(99), v.last().copied().unwrap_or(f64::NAN))
}

fn time(args: &[String]) -> Res<()> {
    let path = args.get(2).ok_or("time needs FILE")?;
    let reps: usize = arg_value(args, "--reps").map(|v| v.parse()).transpose()?.unwrap_or(5).max(1);
    let only: Option<usize> = arg_value(args, "--pair").map(|v| v.parse()).transpose()?;
    let bytes = std::fs::read(path)?;
    let mut r = Reader { b: &bytes, at: 0 };
    if r.take(8)? != MAGIC || r.u64()? != VERSION {
        return Err(format!("{path}: not a QP file of version {VERSION}").into());
    }
    let mut header = [0usize; 8];
    for h in &mut header {
        *h = usize::try_from(r.u64()?)?;
    }
    let [n, nz, _nx, horizon, npairs, nevents, _steps, nlen] = header;
    let name = String::from_utf8(r.take(nlen)?.to_vec())?;
    let mut pairs = Vec::with_capacity(npairs);
    let mut rows = Vec::with_capacity(npairs);
    for _ in 0..npairs {
        let (c, t, m) = (r.u64()? as usize, r.u64()? as usize, r.u64()? as usize);
        r.take(8 * (n * n + m * n + m))?;
        pairs.push((c, t));
        rows.push(m);
    }
    let mut events = Vec::with_capacity(nevents);
    for _ in 0..nevents {
        let kind = r.u64()?;
        r.u64()?;
        let pair = r.u64()? as usize;
        let m = *rows.get(pair).ok_or("bad pair index")?;
        let seed = usize::try_from(r.i64()?).ok();
        let status = r.i64()?;
        let iterations = r.u64()?;
        let eps = r.f64s(1)?[0];
        let z0 = r.f64s(nz)?;
        r.take(8 * (n + m))?;
        let x = r.f64s(n)?;
        events.push(Timed { kind, pair, seed, status, iterations, eps, z0, x });
    }
    // One pair alone (its QPs in order, without the seeds of other pairs):
    // the same solves only where none of its QPs was seeded.
    let mut exact = true;
    if let Some(p) = only {
        if p >= npairs {
            return Err(format!("--pair {p}: the file has {npairs} pairs").into());
        }
        events.retain(|e| e.pair == p);
        exact = events.iter().all(|e| e.seed.is_none());
        for e in &mut events {
            e.seed = None;
        }
    }
    let t0 = Instant::now();
    let (_, tables) = build_tables(&name, Some(horizon), None)?;
    eprintln!("tables of {name} (N = {horizon}) built in {:.1} s", t0.elapsed().as_secs_f64());
    for (&(c, t), &m) in pairs.iter().zip(&rows) {
        let qp = tables.qp(c, t).ok_or("a pair of the file is not in the tables")?;
        if (qp.nvars(), qp.nrows()) != (n, m) {
            return Err("the tables do not match the file".into());
        }
    }
    let setups: Vec<Arc<DualSetup>> = pairs
        .iter()
        .map(|&(c, t)| DualSetup::for_condensed(tables.qp(c, t).unwrap()))
        .collect::<Result<_, _>>()?;
    let mut times = vec![Vec::with_capacity(reps); events.len()];
    let mut iterations = vec![0u32; events.len()];
    for rep in 0..reps {
        let mut replay = Replay::new(&tables, &pairs, &setups);
        for (i, e) in events.iter().enumerate() {
            let out = replay.solve(e.pair, e.seed, e.eps, &e.z0);
            if rep == 0 && exact {
                assert_eq!(
                    status_code(out.status),
                    e.status,
                    "status of QP {i} differs from the file"
                );
                assert_eq!(u64::from(out.iterations), e.iterations, "iterations of QP {i} differ");
                if out.status == QpStatus::Solved {
                    assert!(
                        out.u.iter().zip(&e.x).all(|(a, b)| a.to_bits() == b.to_bits()),
                        "solution of QP {i} differs from the file"
                    );
                }
            }
            if rep == 0 {
                iterations[i] = out.iterations;
            }
            times[i].push(out.seconds * 1e6);
        }
    }
    // A QP's time: the median of its replays.
    let per_qp: Vec<f64> = times
        .into_iter()
        .map(|mut t| {
            t.sort_by(f64::total_cmp);
            t[t.len() / 2]
        })
        .collect();
    let solved = |e: &Timed| e.status == 0 || e.status == 1;
    for (label, pick) in [
        ("step", &(|e: &Timed| e.kind == 1) as &dyn Fn(&Timed) -> bool),
        ("all", &|_: &Timed| true),
    ] {
        let sel: Vec<usize> =
            (0..events.len()).filter(|&i| pick(&events[i]) && solved(&events[i])).collect();
        let (p50, p99, max) = percentiles(sel.iter().map(|&i| per_qp[i]).collect());
        let (i50, i99, imax) = percentiles(sel.iter().map(|&i| f64::from(iterations[i])).collect());
        println!(
            "RESULT solver=ours horizon={horizon} pairs={} set={label} qps={} reps={reps} median_us={p50:.3} p99_us={p99:.3} max_us={max:.3} \
             iter_median={i50} iter_p99={i99} iter_max={imax}",
            only.map_or("all".to_string(), |p| p.to_string()),
            sel.len()
        );
    }
    Ok(())
}

fn main() -> Res<()> {
    let args: Vec<String> = std::env::args().collect();
    match args.get(1).map(String::as_str) {
        Some("export") => export(&args),
        Some("time") => time(&args),
        _ => Err("usage: export_qps export --out FILE [--scenario NAME] [--horizon N] [--steps K] | export_qps time FILE [--reps R] [--pair P]".into()),
    }
}
