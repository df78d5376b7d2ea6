//! The feasible-region study (issue 29): which initial conditions the first
//! problem of a scenario accepts, for a given horizon $N$ and terminal set
//! $\mathcal C$.
//!
//! This module owns the pieces of the study that a test must be able to
//! check (the example `feasible_region` of this crate runs the study and
//! writes its table and figures):
//!
//! - [`one_mode`]: the scenario reduced to its initial mode $(\delta_1,
//!   \varepsilon_1)$ at horizon $N$, whose problem (9) is "the first
//!   problem" of the study (the fixed-mode robust MPC of the initial mode,
//!   the pair $(\delta_1, \delta_1)$);
//! - [`build_tables`]: its offline tables with a terminal set of eq. (13)
//!   chosen by a [`TerminalChoice`] (the LQR maximal RPI set, or a set
//!   supplied by the caller);
//! - [`terminal_system`]: the system and the constraint set of eq. (13),
//!   $z^+ = \hat A z + \hat B u + L_N\hat F\hat w$, $\hat w \in
//!   \widehat{\mathcal W}(\varepsilon, \varepsilon)$, inside $\mathcal
//!   Z_N(\varepsilon, \varepsilon)$, on which [`outer_bound`] runs the
//!   outside-in iteration $\Omega_{k+1} = \Omega_k \cap \mathrm{Pre}(\Omega_k)$
//!   within a budget (every $\Omega_k$ contains the maximal RCI set
//!   $\mathcal C_\infty$, so region$(N, \mathcal C_\infty) \subseteq$
//!   region$(N, \Omega_k)$) and [`grown_set`] the inside-out growth from the
//!   RPI set, verified by [`invariant::verify_rci`];
//! - [`FirstProblem`]: the condensed QP (9) of the initial mode with the
//!   dual active-set solver the controller uses, deciding for
//!   $(\hat x_0, u_{-1})$ whether the problem is feasible (its
//!   [`QpStatus`], with $\hat x_0 = x_0$ and $\varepsilon_k = \varepsilon_1$);
//! - [`sample_starts`]: initial conditions $z_0 = (x_0, u_{-1})$ uniform in
//!   $\mathcal Z = \mathcal S \times \mathcal U$ (rejection from its bounding
//!   box, one seeded ChaCha8 stream), and [`fraction`], the share of them
//!   that is feasible with its 95 % Wilson interval;
//! - [`terminal_bracket`]: how far a mode's terminal set is from
//!   $\mathcal C_\infty$ ($\lambda^\star$, shortfall, volume ratio against
//!   $\Omega_k$), what `rmpc sets --bracket` prints.
//!
//! Everything here is deterministic: the same seed gives the same points and
//! the same verdicts whatever the number of threads (the set recursions
//! decide the same rows on any thread count).

use std::ops::ControlFlow;
use std::sync::Arc;
use std::time::{Duration, Instant};

use anytime::{Tables, TablesOptions};
use faer::{Col, ColRef};
use invariant::{Options, System, Termination, VerifyOptions};
use mpc::{
    CondensedQp, DualActiveSet, DualSettings, ModeData, QpSolver, QpStatus, QpWorkspace,
    TerminalChoice, TerminalStore,
};
use polytope::{LinearMap, Polytope};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::experiment::Experiment;
use crate::scenario::Scenario;

pub use invariant::VolumeRatio as Fraction;

/// Failures of the study.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum StudyError {
    /// Preparing the scenario, building tables or running a loop failed.
    #[error(transparent)]
    Sim(#[from] crate::Error),
    /// An invariant-set computation or the verifier failed.
    #[error("invariant set")]
    Invariant(#[from] invariant::Error),
    /// The initial mode was excluded offline (an empty set): no problem to
    /// study.
    #[error("the initial mode has no problem: {0}")]
    Excluded(String),
    /// The dual active-set solver could not be set up for the QP.
    #[error("QP solver set-up: {0}")]
    Solver(String),
    /// Rejection sampling kept too few of its draws (Z is thin in its
    /// bounding box, or empty).
    #[error("only {found} of {wanted} points of Z in {tries} draws from its bounding box")]
    Sampling {
        /// Points asked for.
        wanted: usize,
        /// Points found.
        found: usize,
        /// Draws made.
        tries: usize,
    },
}

impl From<mpc::Error> for StudyError {
    fn from(e: mpc::Error) -> Self {
        StudyError::Sim(e.into())
    }
}

impl From<anytime::Error> for StudyError {
    fn from(e: anytime::Error) -> Self {
        StudyError::Sim(e.into())
    }
}

impl From<polytope::Error> for StudyError {
    fn from(e: polytope::Error) -> Self {
        StudyError::Sim(e.into())
    }
}

/// The result type of the study.
pub type Result<T> = std::result::Result<T, StudyError>;

/// `scenario` reduced to its initial mode (which becomes mode 1) at horizon
/// `horizon`, prepared: the experiment whose only problem is the study's
/// first problem.
///
/// # Errors
/// The scenario's validation errors.
pub fn one_mode(scenario: &Scenario, horizon: usize) -> Result<Experiment> {
    let mut s = scenario.clone();
    let init = s.initial_mode_index();
    let mode = s.modes.get(init).cloned().ok_or_else(|| {
        StudyError::Excluded(format!("initial mode {} out of range", s.initial_mode))
    })?;
    s.modes = vec![mode];
    s.initial_mode = 1;
    s.horizon = horizon;
    s.prepare().map_err(|e| StudyError::Sim(e.into()))
}

/// The offline tables of the one-mode experiment `exp` ([`one_mode`]) with
/// the terminal set chosen by `choice`, run through the verifier when
/// `verify` is set, cached in `store` when given.
///
/// # Errors
/// [`StudyError::Excluded`] when the mode is excluded (an empty set); the
/// build's errors.
pub fn build_tables(
    exp: &Experiment,
    choice: TerminalChoice,
    verify: bool,
    store: Option<Arc<dyn TerminalStore>>,
) -> Result<Tables> {
    let mut cfg = exp.config().clone();
    cfg.terminal.choice = choice;
    cfg.terminal.verify = verify;
    let mut topts = TablesOptions::default();
    topts.store = store;
    let tables = Tables::build(&cfg, exp.modes(), &topts)?;
    if let Some(x) = tables.exclusion(0) {
        return Err(StudyError::Excluded(format!("{x:?}")));
    }
    Ok(tables)
}

/// The mode data of the one mode of `tables`.
///
/// # Errors
/// [`StudyError::Excluded`] when it has none.
pub fn mode_data(tables: &Tables) -> Result<&ModeData> {
    tables.mode_data(0).ok_or_else(|| StudyError::Excluded("no mode data".to_owned()))
}

/// The problem of eq. (13) of a mode: the system
/// $z^+ = \hat A z + \hat B u + L_N\hat F\hat w$ with $\hat w \in \widehat{\mathcal W}(\varepsilon,
/// \varepsilon)$ and the constraint set $\mathcal Z_N(\varepsilon,
/// \varepsilon)$ (inputs bounded inside the expanded state, so no input set).
///
/// # Errors
/// A set that cannot be formed.
pub fn terminal_system(data: &ModeData) -> Result<(System, Polytope)> {
    let t = data.tightening();
    let (n_h, eps) = (data.horizon(), data.eps());
    let z_n = t.stage_set(n_h, eps, eps);
    let w = LinearMap::new(t.lf_n().to_owned(), t.w_hat(eps, eps)?);
    let e = data.expanded();
    let sys = System::new(e.a_hat.to_owned(), e.b_hat.to_owned(), w)?;
    Ok((sys, z_n))
}

/// A set of the study and the record of its computation.
#[derive(Debug, Clone)]
pub struct StudySet {
    /// The set.
    pub set: Polytope,
    /// Iterations of its recursion.
    pub iterations: usize,
    /// Whether the recursion converged (for [`outer_bound`]: then the set is
    /// the maximal RCI set itself).
    pub converged: bool,
    /// Wall time of the recursion (and of the verifier, for
    /// [`grown_set`]).
    pub elapsed: Duration,
    /// The verifier's worst margin (≥ −tol: RCI), `None` when not verified.
    pub margin: Option<f64>,
}

/// The options of a study recursion: the mode's tolerance, a cap and a
/// wall-clock budget.
fn recursion_options(data: &ModeData, max_iter: usize, budget: Duration) -> Options {
    Options { tol: data.tol(), max_iter, time_budget: Some(budget), ..Default::default() }
}

/// The outside-in iterate $\Omega_k$ of the mode's terminal problem at the
/// deepest iteration reached within `budget` (or `max_iter`), starting from
/// $\mathcal Z_N$ (or from the product of the blocks' sets when only
/// coupling rows couple them, which [`invariant::max_rci`] decides): an
/// outer bound of the maximal RCI set $\mathcal C_\infty$, not invariant
/// unless `converged` (then it is $\mathcal C_\infty$ and `margin` is the
/// exact verifier's).
///
/// # Errors
/// The recursion's errors other than non-convergence.
pub fn outer_bound(data: &ModeData, budget: Duration, max_iter: usize) -> Result<StudySet> {
    let start = Instant::now();
    let (sys, z_n) = terminal_system(data)?;
    let opts = recursion_options(data, max_iter, budget);
    match invariant::max_rci(&sys, &z_n, None, &opts, |_| ControlFlow::Continue(())) {
        Ok(r) => Ok(StudySet {
            converged: r.termination == Termination::Converged,
            margin: r.verdict.map(|v| v.worst_margin),
            set: r.set,
            iterations: r.iterations,
            elapsed: start.elapsed(),
        }),
        Err(invariant::Error::NotConverged(b)) => Ok(StudySet {
            set: b.outer_bound,
            iterations: b.iterations,
            converged: false,
            elapsed: start.elapsed(),
            margin: None,
        }),
        Err(e) => Err(e.into()),
    }
}

/// How far a mode's terminal set $\mathcal C$ is from the maximal RCI set
/// $\mathcal C_\infty$ of its problem (13): $\mathcal C \subseteq \mathcal
/// C_\infty \subseteq \Omega_k$ with $\Omega_k$ the [`outer_bound`] within a
/// budget, measured by [`invariant::bracket()`].
#[derive(Debug, Clone)]
pub struct TerminalBracket {
    /// The outer bound $\Omega_k$ (the maximal set itself when it converged).
    pub outer: StudySet,
    /// The gap between the terminal set and $\Omega_k$: the shrink factor
    /// $\lambda^\star$, the shortfall and the volume ratio.
    pub bracket: invariant::Bracket,
}

/// The iteration cap of [`terminal_bracket`]'s outside-in run: the budget is
/// what stops it.
const BRACKET_MAX_ITER: usize = 10_000;

/// The bracket of a mode's terminal set: the outside-in iterate within
/// `budget` (at least one iteration: the budget is checked between them),
/// then [`invariant::bracket()`] with `samples` Monte Carlo points of the
/// stream `seed` for the volume ratio.
///
/// # Errors
/// Those of [`outer_bound`] and of [`invariant::bracket()`].
pub fn terminal_bracket(
    data: &ModeData,
    budget: Duration,
    samples: usize,
    seed: u64,
) -> Result<TerminalBracket> {
    bracket_by(data, outer_bound(data, budget, BRACKET_MAX_ITER)?, samples, seed)
}

/// The bracket of a mode's terminal set by an outer bound computed
/// elsewhere (e.g. the resumable job of [`crate::outside_in`]).
///
/// # Errors
/// Those of [`invariant::bracket()`].
pub fn bracket_by(
    data: &ModeData,
    outer: StudySet,
    samples: usize,
    seed: u64,
) -> Result<TerminalBracket> {
    let bracket = invariant::bracket(&data.terminal().set, &outer.set, samples, seed, data.tol())?;
    Ok(TerminalBracket { outer, bracket })
}

/// The inside-out growth $K_{k+1} = \mathcal Z_N \cap \mathrm{Pre}(K_k)$
/// from the mode's terminal set (an RCI seed, e.g. the LQR RPI set) for at
/// most `max_iter` steps within `budget`, then verified by the exact RCI
/// verifier ([`invariant::verify_rci`]; `margin` is its worst margin):
/// every iterate is RCI, whatever stopped the growth.
///
/// # Errors
/// The recursion's and the verifier's errors.
pub fn grown_set(data: &ModeData, budget: Duration, max_iter: usize) -> Result<StudySet> {
    let start = Instant::now();
    let (sys, z_n) = terminal_system(data)?;
    let opts = recursion_options(data, max_iter, budget);
    let seed = &data.terminal().set;
    let r = invariant::grow_rci(&sys, &z_n, None, seed, &opts, |_| ControlFlow::Continue(()))?;
    let v = invariant::verify_rci(
        &sys,
        &r.set,
        None,
        &VerifyOptions { tol: data.tol(), ..Default::default() },
    )?;
    Ok(StudySet {
        set: r.set,
        iterations: r.iterations,
        converged: r.termination == Termination::Converged,
        elapsed: start.elapsed(),
        margin: Some(v.worst_margin),
    })
}

/// The first problem (9) of the one mode of a set of tables: its condensed
/// QP and the dual active-set solver of the controller, re-solved for each
/// initial condition.
pub struct FirstProblem<'t> {
    qp: &'t CondensedQp,
    solver: DualActiveSet,
    ws: QpWorkspace,
    eps: f64,
}

impl<'t> FirstProblem<'t> {
    /// The problem of the pair (mode 1, mode 1) of `tables`.
    ///
    /// # Errors
    /// [`StudyError::Excluded`] without that pair, [`StudyError::Solver`]
    /// when the solver cannot be set up.
    pub fn new(tables: &'t Tables) -> Result<Self> {
        Self::of_mode(tables, 0)
    }

    /// The problem of the pair (`mode`, `mode`) of `tables` (0-based), with
    /// that mode's ε: the first problem of a loop that starts in `mode`.
    ///
    /// # Errors
    /// [`StudyError::Excluded`] without that pair, [`StudyError::Solver`]
    /// when the solver cannot be set up.
    pub fn of_mode(tables: &'t Tables, mode: usize) -> Result<Self> {
        let excluded = || StudyError::Excluded(format!("no QP of mode {}", mode + 1));
        let qp = tables.qp(mode, mode).ok_or_else(excluded)?;
        let eps = tables.mode_data(mode).ok_or_else(excluded)?.eps();
        let solver = DualActiveSet::for_condensed(qp, DualSettings::default())
            .map_err(|e| StudyError::Solver(format!("{e:?}")))?;
        Ok(FirstProblem { qp, solver, ws: QpWorkspace::new(qp), eps })
    }

    /// The status of the problem at $\hat x_0 = $ `x0` (the first `n`
    /// entries of `z0`) and $u_{-1}$ (the rest), with $\varepsilon_k$ the
    /// mode's ε: the initial-state check, then the QP solve, as the
    /// controller's step decides. A cold start every time (the verdict does
    /// not depend on the previous point). A `z0` of the wrong length is
    /// [`QpStatus::NumericalFailure`].
    pub fn status(&mut self, z0: &[f64]) -> QpStatus {
        let n = self.qp.nx();
        if z0.len() != self.qp.nz() {
            return QpStatus::NumericalFailure;
        }
        let x = ColRef::from_slice(&z0[..n]);
        let u = ColRef::from_slice(&z0[n..]);
        self.solver.set_working_set(&[]);
        self.qp.solve_into(&mut self.solver, x, u, self.eps, &mut self.ws).status
    }

    /// Whether the problem is feasible at `z0` (its solve ends
    /// [`QpStatus::Solved`]).
    pub fn feasible(&mut self, z0: &[f64]) -> bool {
        self.status(z0) == QpStatus::Solved
    }
}

/// The draws [`sample_starts`] may spend per point it returns.
pub const MAX_TRIES_PER_POINT: usize = 10_000;

/// `count` initial conditions $z_0 = (x_0, u_{-1})$ uniform in the
/// constraint set $\mathcal Z = \mathcal S \times \mathcal U$ of `exp`, by
/// rejection from its bounding box, from one ChaCha8 stream seeded by
/// `seed` (the same seed, the same points).
///
/// # Errors
/// A constraint set without a bounding box (unbounded);
/// [`StudyError::Sampling`] when fewer than one draw in [`MAX_TRIES_PER_POINT`]
/// lands in $\mathcal Z$.
pub fn sample_starts(exp: &Experiment, count: usize, seed: u64) -> Result<Vec<Vec<f64>>> {
    let z = &exp.config().constraints;
    let bb = z.bounding_box()?;
    let (lo, hi) = (bb.lo(), bb.hi());
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut out = Vec::with_capacity(count);
    let tol = exp.config().tol;
    let budget = count.saturating_mul(MAX_TRIES_PER_POINT);
    let mut tries = 0usize;
    while out.len() < count {
        if tries >= budget {
            return Err(StudyError::Sampling { wanted: count, found: out.len(), tries });
        }
        tries += 1;
        let p = Col::from_fn(lo.nrows(), |i| lo[i] + (hi[i] - lo[i]) * rng.random::<f64>());
        if z.contains(p.as_ref(), tol) {
            out.push(p.iter().copied().collect());
        }
    }
    Ok(out)
}

/// The share of `verdicts` that is `true`, with its 95 % Wilson interval.
pub fn fraction(verdicts: &[bool]) -> Fraction {
    Fraction::from_counts(verdicts.iter().filter(|&&v| v).count(), verdicts.len())
}

#[cfg(test)]
mod tests;
