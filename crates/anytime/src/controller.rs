//! The controller of Algorithm 1.
//!
//! This module owns [`Controller`]: construction of all offline data (one
//! `mpc::ModeData` per mode, one `mpc::CondensedQp` and one QP solver per
//! pair (δ_k, δ) of current and candidate mode) and the online step, which
//! solves $\mathbb P_{\delta,\varepsilon}(\hat x_k, \delta_k, \varepsilon_k,
//! u_{k-1})$ for every mode and picks
//! $\arg\min_{(\delta,\varepsilon)} J^\star_{\delta,\varepsilon} + \alpha\,\pi(\delta)$.
//! Its options are [`crate::options`]'s; the submodules hold the
//! measurement behind [`Parallelism::Auto`] (`calibrate`,
//! [`Controller::calibrate`]), the shifted plan of eq. (15) (`shifted`),
//! the online step and the preparation phase (`online`) and the plant's
//! coordinates against the tables' (`coordinates`).

mod calibrate;
mod coordinates;
mod online;
mod shifted;

use coordinates::{deviation, input_rows};

use crate::error::{Error, Exclusion, Result};
use crate::limits::SolverLimits;
use crate::mode::Mode;
use crate::options::{Backend, ControllerOptions};
use crate::parallel::Calibration;
use crate::selection::Scorer;
use crate::step::{EstimateFault, Step};
use crate::tables::Tables;
use faer::{Col, ColRef, Mat};
use mpc::Parallelism;
use mpc::{
    ClarabelQp, DualActiveSet, ModeData, MpcSolution, QpOutcome, QpSolver, QpStatus, QpWorkspace,
};
use std::sync::Arc;

/// The steps [`Controller::prime`] times each way to resolve
/// [`Parallelism::Auto`].
pub const CALIBRATION_STEPS: usize = 25;

/// One candidate mode's solver state for a fixed current mode (allocated
/// once at construction, reused at every step). The problem itself is
/// `tables.pairs(current)[slot]`.
struct Pair {
    mode: usize,
    solver: Box<dyn QpSolver>,
    ws: QpWorkspace,
    outcome: QpOutcome,
    /// The working set to start the next solve from, carried over from the
    /// pair of the same candidate mode under the previous current mode when
    /// the current mode changed (empty: the pair's own last working set).
    /// Capacity for every variable, allocated once.
    seed: Vec<usize>,
}

impl Pair {
    /// Solves this pair's problem at $(\hat x, u_{k-1})$ with the error
    /// bound `eps_k` of the mode in force, first loading the seeded working
    /// set if there is one (see `Controller::seed_row`).
    fn solve(
        &mut self,
        qp: &mpc::CondensedQp,
        x_hat: ColRef<'_, f64>,
        u_prev: ColRef<'_, f64>,
        eps_k: f64,
    ) {
        if !self.seed.is_empty() {
            self.solver.set_working_set(&self.seed);
            self.seed.clear();
        }
        self.outcome = qp.solve_into(self.solver.as_mut(), x_hat, u_prev, eps_k, &mut self.ws);
    }
}

/// The plan chosen at the last step: enough to rebuild its nominal
/// trajectory and shift it (eq. 15) if the next step's solves fail.
struct Plan {
    /// `pairs[current][slot]` that produced it.
    current: usize,
    slot: usize,
    z0: Col<f64>,
    u: Col<f64>,
    valid: bool,
}

/// The controller of Algorithm 1 (or, built by [`Controller::fixed_mode`],
/// the fixed-mode robust MPC of one mode) on shared offline [`Tables`].
pub struct Controller {
    tables: Arc<Tables>,
    alpha: f64,
    /// `pairs[c]`: the solver state of every candidate of current mode `c`
    /// (for a fixed-mode controller, only its own mode).
    pairs: Vec<Vec<Pair>>,
    /// `slots[c][i]`: index in `tables.pairs(c)` of `pairs[c][i]`.
    slots: Vec<Vec<usize>>,
    /// The one mode of a fixed-mode controller.
    fixed: Option<usize>,
    initial_mode: usize,
    parallelism: Parallelism,
    current: usize,
    /// $u_{k-1}$ in the tables' coordinates ($u_{k-1} - u_s$ with a
    /// set-point, see `coordinates`).
    u_prev: Col<f64>,
    /// $u_{k-1}$ in the plant's coordinates (what [`Decision::Apply`] and
    /// [`Controller::previous_input`] give).
    applied: Col<f64>,
    /// $\hat x_k - x_s$ of a step (with a set-point; $n_x$).
    x_dev: Col<f64>,
    plan: Plan,
    /// The shifted plan being followed after a fallback.
    shifted: Option<shifted::ShiftedPlan>,
    /// The rows of $\mathcal U$ (the rows of $\mathcal Z$ on $u_{k-1}$ alone)
    /// as (unit normal on u, bound), for [`clip_to_input_set`].
    input_rows: Vec<(Col<f64>, f64)>,
    /// `tables.config().tol.abs`.
    tol_abs: f64,
    /// The solver limits set by [`Controller::set_solver_limits`].
    limits: SolverLimits,
    /// Whether the next step's solves are capped at zero iterations
    /// ([`Controller::cap_next_step`]).
    cap_next: bool,
    /// The options it was built with (for the twin of [`Controller::calibrate`]).
    options: ControllerOptions,
    /// What [`Controller::calibrate`] measured (resolves [`Parallelism::Auto`]).
    calibration: Option<Calibration>,
    /// The predicted next estimate of [`Controller::prepare`] ($n_x$).
    predicted: Col<f64>,
    /// The mode-selection rule and its state.
    scorer: Scorer,
    /// The current mode of the last step that solved its problems: when the
    /// next one differs, its pairs start from these pairs' working sets.
    last_row: Option<usize>,
    /// Whether [`Controller::prepare`] has nothing (left) to do: set by it
    /// and by `prime`, cleared by every step that solved its problems.
    prepared: bool,
}

const _: () = {
    const fn assert_send<T: Send>() {}
    assert_send::<Controller>();
};

impl std::fmt::Debug for Controller {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Controller")
            .field("modes", &self.tables.modes())
            .field("alpha", &self.alpha)
            .field("fixed", &self.fixed)
            .field("current", &self.current)
            .finish_non_exhaustive()
    }
}

impl Controller {
    /// Algorithm 1 on `tables`, starting in `options.initial_mode` with
    /// previous input `options.u_prev` (Algorithm 1, line 2). This builds
    /// the per-pair solver workspaces; all offline data comes from `tables`.
    ///
    /// # Errors
    /// [`Error::BadAlpha`], [`Error::InitialModeOutOfRange`],
    /// [`Error::BadInitialInput`]; [`Error::Dual`] or [`Error::Mpc`] when a
    /// solver cannot be set up.
    pub fn new(tables: Arc<Tables>, options: ControllerOptions) -> Result<Self> {
        Self::build(tables, None, options)
    }

    /// The fixed-mode robust MPC of mode `mode` (0-based) on the same
    /// tables: every step solves only that mode's problem and stays in it.
    /// It starts in `mode` (`options.initial_mode` is ignored).
    ///
    /// # Errors
    /// [`Error::ModeExcluded`] if `mode` was excluded offline,
    /// [`Error::InitialModeOutOfRange`] if it is not in the table; otherwise
    /// as [`Controller::new`].
    pub fn fixed_mode(
        tables: Arc<Tables>,
        mode: usize,
        options: ControllerOptions,
    ) -> Result<Self> {
        if mode >= tables.modes().len() {
            return Err(Error::InitialModeOutOfRange { index: mode, modes: tables.modes().len() });
        }
        if tables.mode_data(mode).is_none() {
            return Err(Error::ModeExcluded { mode });
        }
        Self::build(tables, Some(mode), ControllerOptions { initial_mode: mode, ..options })
    }

    fn build(tables: Arc<Tables>, fixed: Option<usize>, o: ControllerOptions) -> Result<Self> {
        let n_modes = tables.modes().len();
        if !(o.alpha.is_finite() && o.alpha >= 0.0) {
            return Err(Error::BadAlpha { alpha: o.alpha });
        }
        if o.initial_mode >= n_modes {
            return Err(Error::InitialModeOutOfRange { index: o.initial_mode, modes: n_modes });
        }
        let cfg = tables.config();
        let nu = cfg.plant.nu();
        let u_prev = o.u_prev.clone().unwrap_or_else(|| Col::zeros(nu));
        if u_prev.nrows() != nu || !u_prev.is_all_finite() {
            return Err(Error::BadInitialInput { expected: nu });
        }
        o.selection.validate().map_err(|reason| Error::BadSelection { reason })?;
        let backend = o.backend;
        let mut pairs: Vec<Vec<Pair>> = Vec::with_capacity(n_modes);
        let mut slots: Vec<Vec<usize>> = Vec::with_capacity(n_modes);
        for c in 0..n_modes {
            let mut row = Vec::new();
            let mut row_slots = Vec::new();
            // A fixed-mode controller is only ever in its own mode.
            let reachable = match fixed {
                Some(f) => c == f,
                None => c == o.initial_mode || tables.mode_data(c).is_some(),
            };
            if reachable {
                for (slot, p) in tables.pairs(c).iter().enumerate() {
                    if fixed.is_some_and(|f| p.mode != f) {
                        continue;
                    }
                    let t = p.mode;
                    let solver: Box<dyn QpSolver> = match backend {
                        Backend::DualActiveSet(settings) => {
                            Box::new(DualActiveSet::from_setup(p.dual.clone(), settings))
                        }
                        Backend::Clarabel { form, tol } => {
                            let mut c = ClarabelQp::new(&p.qp, form);
                            if let Some(t) = tol {
                                c = c.and_then(|c| c.with_tolerance(t));
                            }
                            Box::new(c.map_err(|source| Error::Mpc { mode: t, source })?)
                        }
                    };
                    let ws = QpWorkspace::new(&p.qp);
                    let outcome = QpOutcome {
                        status: QpStatus::NumericalFailure,
                        cost: f64::INFINITY,
                        elapsed: Default::default(),
                        iterations: 0,
                    };
                    let seed = Vec::with_capacity(p.qp.nvars());
                    row.push(Pair { mode: t, solver, ws, outcome, seed });
                    row_slots.push(slot);
                }
            }
            pairs.push(row);
            slots.push(row_slots);
        }
        let (nz, nv) = (cfg.plant.nx() + nu, nu * (cfg.horizon + 1));
        let applied = u_prev.clone();
        let u_prev = match tables.operating_point() {
            Some(op) => Col::from_fn(nu, |i| u_prev[i] - op.u()[i]),
            None => u_prev,
        };
        Ok(Controller {
            alpha: o.alpha,
            pairs,
            slots,
            fixed,
            initial_mode: o.initial_mode,
            parallelism: o.parallelism,
            current: o.initial_mode,
            u_prev,
            applied,
            x_dev: Col::zeros(cfg.plant.nx()),
            plan: Plan { current: 0, slot: 0, z0: Col::zeros(nz), u: Col::zeros(nv), valid: false },
            shifted: None,
            input_rows: input_rows(cfg),
            tol_abs: cfg.tol.abs,
            limits: SolverLimits::NONE,
            cap_next: false,
            scorer: Scorer::new(o.selection, cfg, tables.modes()),
            calibration: None,
            predicted: Col::zeros(cfg.plant.nx()),
            options: o,
            last_row: None,
            prepared: true,
            tables,
        })
    }

    /// The shared offline tables.
    pub fn tables(&self) -> &Arc<Tables> {
        &self.tables
    }

    /// The mode table.
    pub fn modes(&self) -> &[Mode] {
        self.tables.modes()
    }

    /// The one mode of a fixed-mode controller (`None` for Algorithm 1).
    pub fn fixed(&self) -> Option<usize> {
        self.fixed
    }

    /// The mode this controller started in (and restarts in by [`Controller::reset`]).
    pub fn initial_mode(&self) -> usize {
        self.initial_mode
    }

    /// α.
    pub fn alpha(&self) -> f64 {
        self.alpha
    }

    /// Modes removed offline, with the reason.
    pub fn excluded(&self) -> &[Exclusion] {
        self.tables.excluded()
    }

    /// Offline data of mode `i` (`None` if it was excluded or is out of range).
    pub fn mode_data(&self, i: usize) -> Option<&ModeData> {
        self.tables.mode_data(i)
    }

    /// The condensed QP of pair `pairs[current][slot]`.
    fn pair_qp(&self, current: usize, slot: usize) -> &mpc::CondensedQp {
        &self.tables.pairs(current)[self.slots[current][slot]].qp
    }

    /// The input sequence $U = (u_{k|k}, …, u_{k+N|k})$ of the last solve of
    /// candidate mode `target` when `current` was the current mode (valid
    /// when that solve's status was solved).
    pub fn last_inputs(&self, current: usize, target: usize) -> Option<ColRef<'_, f64>> {
        self.pairs.get(current)?.iter().find(|p| p.mode == target).map(|p| p.ws.u.as_ref())
    }

    /// The current mode $(\delta_k, \varepsilon_k)$.
    pub fn current_mode(&self) -> usize {
        self.current
    }

    /// The input applied at the previous step, $u_{k-1}$ (in the plant's
    /// coordinates, with a set-point too).
    pub fn previous_input(&self) -> ColRef<'_, f64> {
        self.applied.as_ref()
    }

    /// The full solution (inputs and nominal states) of the mode chosen at
    /// the last step, rebuilt from the stored plan (this allocates), in the
    /// tables' coordinates (deviations from [`Tables::operating_point`]
    /// with a set-point, as [`Controller::last_inputs`]).
    pub fn last_solution(&self) -> Option<MpcSolution> {
        if !self.plan.valid {
            return None;
        }
        let pair = &self.pairs[self.plan.current][self.plan.slot];
        let qp = self.pair_qp(self.plan.current, self.plan.slot);
        let (nx, nu) = (qp.nx(), qp.nu());
        let x = self.plan.z0.subrows(0, nx);
        let up = self.plan.z0.subrows(nx, nu);
        let u = self.plan.u.as_ref();
        let inputs = Mat::from_fn(nu, qp.horizon() + 1, |i, j| u[j * nu + i]);
        Some(MpcSolution {
            status: QpStatus::Solved,
            first_input: inputs.col(0).to_owned(),
            states: qp.states(x, up, u),
            cost: qp.cost(x, up, u),
            inputs,
            elapsed: pair.outcome.elapsed,
        })
    }

    /// Real-time controls: an iteration cap and a wall-time budget for every
    /// QP solve of later steps ([`SolverLimits`], validated by
    /// [`SolverLimits::new`]; [`SolverLimits::NONE`]: no limit beyond the
    /// backend's default). A solve that hits a limit counts as undecided;
    /// see [`Controller::step_into`] for the fallback.
    pub fn set_solver_limits(&mut self, limits: SolverLimits) {
        self.limits = limits;
        self.apply_limits(limits.max_iter(), limits.time_budget());
    }

    /// The solver limits set by [`Controller::set_solver_limits`].
    pub fn solver_limits(&self) -> SolverLimits {
        self.limits
    }

    fn apply_limits(&mut self, max_iter: Option<usize>, time_budget: Option<std::time::Duration>) {
        for row in &mut self.pairs {
            for p in row {
                p.solver.set_limits(max_iter, time_budget);
            }
        }
    }

    /// Prepares the solvers for a run that starts near `x_hat`: solves every
    /// (current, candidate) problem once at $(\hat x, u_{k-1})$ (and those of
    /// the mode in force a second time, warm, to leave the first step's data
    /// in cache), so that the
    /// first online step of each pair is warm-started from the working set
    /// of a nearby problem instead of a cold one. The controller's state
    /// (mode, $u_{k-1}$, plan) is unchanged, and so are the decisions up to
    /// the round-off of the QP solutions. Call it before the loop, as part
    /// of the offline preparation: on the case study it takes the first
    /// step from about 50 active-set iterations per problem to one or two.
    ///
    /// # Errors
    /// With [`Parallelism::Auto`] and no calibration yet, it first runs
    /// [`Controller::calibrate`] at `x_hat` and returns its error, if any.
    ///
    /// # Panics
    /// If `x_hat` has the wrong length.
    #[track_caller]
    pub fn prime(&mut self, x_hat: ColRef<'_, f64>) -> Result<()> {
        if self.parallelism == Parallelism::Auto && self.calibration.is_none() {
            self.calibrate(x_hat, CALIBRATION_STEPS)?;
        }
        // Every pair is now warm near x_hat: nothing to carry over.
        self.last_row = None;
        self.prepared = true;
        let offset = self.tables.operating_point().map(|op| op.x().to_owned());
        let mut dev = Col::zeros(x_hat.nrows());
        let x_hat = deviation(x_hat, offset.as_ref().map(|c| c.as_ref()), &mut dev);
        let Controller { tables, pairs, slots, u_prev, current, .. } = self;
        let modes = tables.modes();
        // Every pair once, the mode in force's last; then those once more,
        // warm at the same point (one iteration each, same working sets and
        // decisions). The cold solves leave the first step's data partly out
        // of cache; the second pass touches what a step touches (callgrind,
        // 2 MiB cache, N = 100: step 0's misses 10,163 → 400, `worst_case`).
        let n_rows = pairs.len();
        let order = (0..n_rows).map(|i| (*current + 1 + i) % n_rows).chain([*current]);
        for c in order {
            let row = &mut pairs[c];
            let problems = tables.pairs(c);
            for (i, p) in row.iter_mut().enumerate() {
                let qp = &problems[slots[c][i]].qp;
                p.outcome = qp.solve_into(
                    p.solver.as_mut(),
                    x_hat,
                    u_prev.as_ref(),
                    modes[c].eps,
                    &mut p.ws,
                );
            }
        }
        Ok(())
    }

    /// Fault injection: the solves of the next step (only) stop at once with
    /// [`QpStatus::MaxIterations`], as when a real-time budget is exhausted,
    /// so that step applies the shifted plan of eq. (15) (see
    /// [`Controller::step_into`]). The limits of
    /// [`Controller::set_solver_limits`] are restored after it.
    pub fn cap_next_step(&mut self) {
        self.cap_next = true;
    }

    /// Sets how steps solve their per-mode problems.
    pub fn set_parallelism(&mut self, p: Parallelism) {
        self.parallelism = p;
    }

    /// How steps solve their per-mode problems, as set.
    pub fn parallelism(&self) -> Parallelism {
        self.parallelism
    }

    /// What [`Controller::calibrate`] measured last (`None`: never calibrated).
    pub fn calibration(&self) -> Option<&Calibration> {
        self.calibration.as_ref()
    }

    /// The parallelism steps use now: [`Parallelism::Auto`] resolved by the
    /// calibration (sequential until there is one).
    pub fn effective_parallelism(&self) -> Parallelism {
        match self.parallelism {
            Parallelism::Auto => self.calibration.map_or(Parallelism::Sequential, |c| c.choice),
            p => p,
        }
    }

    /// Restarts the closed loop in `mode` with previous input `u_prev`, keeping
    /// all offline data.
    ///
    /// # Errors
    /// [`Error::InitialModeOutOfRange`] if `mode` has no problems (out of
    /// range, or excluded and not the mode the controller was built to start
    /// in); [`Error::BadInitialInput`].
    pub fn reset(&mut self, mode: usize, u_prev: ColRef<'_, f64>) -> Result<()> {
        let n_modes = self.tables.modes().len();
        if mode >= n_modes || self.pairs[mode].is_empty() {
            return Err(Error::InitialModeOutOfRange { index: mode, modes: n_modes });
        }
        if u_prev.nrows() != self.u_prev.nrows() || !u_prev.is_all_finite() {
            return Err(Error::BadInitialInput { expected: self.u_prev.nrows() });
        }
        self.current = mode;
        // In place: a reset between episodes allocates nothing.
        self.set_previous(u_prev);
        self.plan.valid = false;
        self.shifted = None;
        self.cap_next = false;
        Ok(())
    }

    /// One step of Algorithm 1 for the estimate `x_hat` (produced in the
    /// current mode): solves every surviving mode's problem, applies the
    /// argmin of $J^\star + \alpha\pi(\delta)$ (ties: lowest index) and moves
    /// to that mode. This allocates the returned [`Step`]; a real-time loop
    /// calls [`Controller::step_into`] with a reused one.
    ///
    /// # Panics
    /// If `x_hat` has the wrong length.
    #[track_caller]
    pub fn step(&mut self, x_hat: ColRef<'_, f64>) -> Step {
        let mut out = Step::empty();
        self.step_into(x_hat, &mut out);
        out
    }

    /// [`Controller::step`] into a reused [`Step`]. After the first call with
    /// the same `out`, a step in which some mode's solve reaches a verdict
    /// does not allocate (with [`Parallelism::Sequential`] and the dual
    /// active-set backend; tested over a 400-step closed loop by the `alloc`
    /// test of `e2e`). Not covered: a step that falls back to the shifted
    /// plan of eq. (15), which builds that plan in new buffers, and
    /// [`Parallelism::Rayon`].
    ///
    /// # Algorithm
    /// Algorithm 1, lines 4–11. When no mode is solved but some solve stopped
    /// without a verdict (iteration cap, time budget, numerical failure), and
    /// the last step produced a plan, the controller does not trust a
    /// truncated iterate: it applies the shifted previous plan of eq. (15),
    /// feasible by Theorem 1, stays in the previous mode and sets
    /// [`Step::fallback`]. Only when every solve is certified infeasible (or
    /// rejected before the QP) is the decision [`Decision::NoneFeasible`](crate::Decision::NoneFeasible);
    /// the state is then unchanged.
    ///
    /// # Panics
    /// If `x_hat` has the wrong length.
    ///
    /// An estimate with a NaN or infinite entry is detected
    /// ([`EstimateFault::NonFinite`]) and handled as a missing one
    /// ([`Controller::step_missing_into`]).
    #[track_caller]
    pub fn step_into(&mut self, x_hat: ColRef<'_, f64>, out: &mut Step) {
        if !x_hat.is_all_finite() {
            self.step_without_estimate(EstimateFault::NonFinite, out);
            return;
        }
        // The tables' coordinates: x̂ − x_s with a set-point (no allocation).
        let mut dev = std::mem::replace(&mut self.x_dev, Col::zeros(0));
        let x_hat = deviation(x_hat, self.x_s(), &mut dev);
        if self.cap_next {
            self.apply_limits(Some(0), self.limits.time_budget());
            self.solve_step(x_hat, out);
            self.cap_next = false;
            self.apply_limits(self.limits.max_iter(), self.limits.time_budget());
        } else {
            self.solve_step(x_hat, out);
        }
        self.x_dev = dev;
    }

    /// [`Controller::step_into`] for an estimate that arrived `latency`
    /// seconds after the sampling instant. When the latency exceeds the
    /// delay $\delta_k$ of the mode in force (the estimate is late: $u_k$
    /// is due at $t_k + \delta_k$), the estimate is not used and the step
    /// is handled as a missing one with [`EstimateFault::Late`]. A NaN
    /// latency counts as late.
    ///
    /// # Panics
    /// If `x_hat` has the wrong length.
    #[track_caller]
    pub fn step_timed_into(&mut self, x_hat: ColRef<'_, f64>, latency: f64, out: &mut Step) {
        let delay = self.tables.modes()[self.current].delay;
        if latency.is_nan() || latency > delay {
            self.step_without_estimate(EstimateFault::Late, out);
        } else {
            self.step_into(x_hat, out);
        }
    }

    /// A step without an estimate (the estimator returned nothing). The
    /// controller applies the next input of its last plan through eq. (15)
    /// with $\hat w_k = 0$, i.e. taking the plan's nominal prediction
    /// $\bar z^\star_{k|k-1}$ for the estimate, stays in the plan's mode and
    /// sets [`Step::fallback`] and [`Step::estimate_fault`]. No problem is
    /// solved. Without a plan (at the first step, or after a step without
    /// a feasible mode) the decision is [`Decision::NoneFeasible`](crate::Decision::NoneFeasible).
    ///
    /// Guarantee: the input lies in $\mathcal U$ (it is a feasible input of
    /// the shifted plan). Theorem 2's state guarantee assumes a corrected
    /// plan at every step (the feedback $K\hat w_k$ of eq. 15 needs the
    /// estimate), so the state constraint after a missing estimate is not
    /// covered by the theorem; the closed-loop tests measure it.
    pub fn step_missing_into(&mut self, out: &mut Step) {
        self.step_without_estimate(EstimateFault::Missing, out);
    }
}
