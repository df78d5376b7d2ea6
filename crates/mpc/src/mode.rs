//! Offline data of one estimator mode (δ, ε).
//!
//! This module owns [`RmpcConfig`] (the problem apart from the modes),
//! [`Feedback`] (how the candidate gains $K_j(\delta)$ of eq. 11 are chosen)
//! and [`ModeData`]: the delayed and expanded models (eq. 2, 8), the gains and
//! transition matrices $L_j$ (eq. 11), the tightening vectors (eq. 10, 12,
//! 14), the terminal set $\mathcal C(\delta, \varepsilon)$ (eq. 13) and the
//! emptiness diagnostics of all of them.

use crate::diagnostics::{Diagnostics, EmptyCause, EmptyStage, check_set};
use crate::disturbance::Disturbance;
use crate::error::{Error, Result, check_finite, empty_error};
use crate::error_shape::ErrorShape;
use crate::expanded::ExpandedLti;
use crate::lqr::{DareOptions, dlqr, transition_matrices};
use crate::mixed::{MixedInputs, MixedRows, MixedTightening};
use crate::model::{DelayedLti, PlantModel};
use crate::terminal::method::{TerminalChoice, TerminalOptions};
use crate::terminal::{
    KeyInputs, TerminalKey, TerminalProblem, TerminalRecord, TerminalSet, TerminalStore,
};
use crate::tighten::Tightening;
use faer::{Mat, MatRef};
use polytope::{LinearMap, Norm, Polytope};
use std::ops::ControlFlow;
use std::sync::Arc;
use std::time::Duration;

/// How the candidate feedback gains $K_j(\delta)$ ($j = 0..N-1$) are chosen.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Feedback {
    /// The discrete LQR gain of $(\hat A(\delta), \hat B(\delta))$ with these
    /// weights on $z$ and $u$, for every $j$ (the case study's choice).
    Lqr {
        /// State weight ($n+m$ square, $\succeq 0$).
        #[serde(with = "polytope::serde_faer::mat")]
        q: Mat<f64>,
        /// Input weight ($m$ square, $\succ 0$).
        #[serde(with = "polytope::serde_faer::mat")]
        r: Mat<f64>,
    },
    /// One gain ($m \times (n+m)$) for every $j$, the same for every δ.
    Gain(#[serde(with = "polytope::serde_faer::mat")] Mat<f64>),
    /// $K_0, …, K_{N-1}$ (exactly N gains), the same for every δ.
    Sequence(#[serde(with = "polytope::serde_faer::mats")] Vec<Mat<f64>>),
}

/// The robust MPC problem apart from the estimator modes.
#[derive(Clone, serde::Serialize, serde::Deserialize)]
pub struct RmpcConfig {
    /// The plant, in continuous time (sampled with delay by eq. 2) or in
    /// discrete time ([`PlantModel`]).
    pub plant: PlantModel,
    /// Sampling period T.
    pub period: f64,
    /// $\mathcal Z = \mathcal S \times \mathcal U$ on $z = (x, u_{k-1})$ ($n+m$ dimensions).
    pub constraints: Polytope,
    /// $\mathcal W$ bounding $w_k$ ($n$ dimensions); `Point::origin(n)` for $\{0\}$.
    #[serde(with = "crate::disturbance::disturbance_serde")]
    pub disturbance: Disturbance,
    /// The norm of $\mathcal E(\varepsilon) = \{e : \|e\| \le \varepsilon\}$
    /// for the modes built by [`ModeData::build`]; a mode with an error set
    /// of its own ([`ModeData::build_with_shape`]) ignores it.
    pub error_norm: Norm,
    /// Stage cost $x^\top Q x$ ($n$ square, $\succeq 0$).
    #[serde(with = "polytope::serde_faer::mat")]
    pub q: Mat<f64>,
    /// Stage cost $u^\top R u$ ($m$ square, $\succ 0$).
    #[serde(with = "polytope::serde_faer::mat")]
    pub r: Mat<f64>,
    /// Rate cost $\Delta u^\top R_\Delta \Delta u$ on $\Delta u_j = u_j -
    /// u_{j-1}$ ($m$ square, $\succeq 0$; all zeros for none), added to the
    /// stage cost for $j = 0..N$ with $u_{-1}$ the previous input that
    /// $\bar z_0$ carries (eq. 8). It changes the cost (9a) only, not the
    /// constraints, so Theorem 2 holds as without it.
    #[serde(with = "polytope::serde_faer::mat")]
    pub rate: Mat<f64>,
    /// Rows on $(x_k, u_{k-1}, u_k)$ at every stage $k = 0..N$: rate limits
    /// on $\Delta u_k$, mixed state–input rows, outputs with feedthrough
    /// ([`crate::mixed`]); none by default. They are tightened like the rows
    /// of $\mathcal Z$ and enter the terminal set under the terminal gain,
    /// so Theorem 2 holds with them; they need
    /// [`crate::TerminalChoice::MaxRpiLqr`].
    pub mixed: MixedRows,
    /// Horizon N ≥ 1.
    pub horizon: usize,
    /// Candidate feedback.
    pub feedback: Feedback,
    /// Terminal-set method and iteration caps.
    pub terminal: TerminalOptions,
    /// The one tolerance of every set predicate of the MPC (emptiness,
    /// containment, the invariant-set recursions and their verifier, the
    /// initial-state check): absolute distances on normalized rows.
    pub tol: polytope::Tol,
}

impl std::fmt::Debug for RmpcConfig {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RmpcConfig")
            .field("nx", &self.plant.nx())
            .field("nu", &self.plant.nu())
            .field("period", &self.period)
            .field("horizon", &self.horizon)
            .field("error_norm", &self.error_norm)
            .field("terminal", &self.terminal)
            .finish_non_exhaustive()
    }
}

impl RmpcConfig {
    /// Checks shapes and values.
    ///
    /// # Errors
    /// [`Error::Shape`], [`Error::NonFinite`], [`Error::ZeroHorizon`],
    /// [`Error::BadPeriod`], [`Error::FeedbackLength`].
    pub fn validate(&self) -> Result<()> {
        let n = self.plant.nx();
        let m = self.plant.nu();
        if !(self.period.is_finite() && self.period > 0.0) {
            return Err(Error::BadPeriod { period: self.period });
        }
        if self.horizon == 0 {
            return Err(Error::ZeroHorizon);
        }
        let shapes = [
            ("constraints dimension", self.constraints.dim(), n + m),
            ("disturbance dimension", self.disturbance.dim(), n),
            ("Q rows", self.q.nrows(), n),
            ("Q columns", self.q.ncols(), n),
            ("R rows", self.r.nrows(), m),
            ("R columns", self.r.ncols(), m),
            ("rate weight rows", self.rate.nrows(), m),
            ("rate weight columns", self.rate.ncols(), m),
        ];
        for (what, found, expected) in shapes {
            if found != expected {
                return Err(Error::Shape { what, expected, found });
            }
        }
        check_finite("Q", self.q.as_ref())?;
        check_finite("R", self.r.as_ref())?;
        check_finite("rate weight", self.rate.as_ref())?;
        self.mixed.check_width(n, m)?;
        match &self.feedback {
            Feedback::Lqr { q, r } => {
                for (what, found, expected) in [
                    ("feedback Q rows", q.nrows(), n + m),
                    ("feedback Q columns", q.ncols(), n + m),
                    ("feedback R rows", r.nrows(), m),
                    ("feedback R columns", r.ncols(), m),
                ] {
                    if found != expected {
                        return Err(Error::Shape { what, expected, found });
                    }
                }
            }
            Feedback::Gain(k) => check_gain(k, n + m, m)?,
            Feedback::Sequence(ks) => {
                if ks.len() != self.horizon {
                    return Err(Error::FeedbackLength { expected: self.horizon, found: ks.len() });
                }
                for k in ks {
                    check_gain(k, n + m, m)?;
                }
            }
        }
        Ok(())
    }
}

fn check_gain(k: &Mat<f64>, nz: usize, m: usize) -> Result<()> {
    if k.nrows() != m {
        return Err(Error::Shape { what: "feedback gain rows", expected: m, found: k.nrows() });
    }
    if k.ncols() != nz {
        return Err(Error::Shape { what: "feedback gain columns", expected: nz, found: k.ncols() });
    }
    check_finite("feedback gain", k.as_ref())
}

/// The candidate gains $K_0, …, K_{N-1}$ of eq. (11) chosen by `feedback` for
/// the expanded model $(\hat A(\delta), \hat B(\delta))$, and the
/// time-invariant gain of the LQR RPI terminal set (the LQR gain, the given
/// gain, or the last of the sequence).
///
/// # Errors
/// Those of [`dlqr`] for [`Feedback::Lqr`].
fn candidate_gains(
    feedback: &Feedback,
    expanded: &ExpandedLti,
    n_h: usize,
) -> Result<(Vec<Mat<f64>>, Mat<f64>)> {
    Ok(match feedback {
        Feedback::Lqr { q, r } => {
            let k = dlqr(
                expanded.a_hat.as_ref(),
                expanded.b_hat.as_ref(),
                q.as_ref(),
                r.as_ref(),
                &DareOptions::default(),
            )?
            .k;
            (vec![k.clone(); n_h], k)
        }
        Feedback::Gain(k) => (vec![k.clone(); n_h], k.clone()),
        Feedback::Sequence(ks) => (ks.clone(), ks[ks.len() - 1].clone()),
    })
}

/// The emptiness checks of the tightened stage sets
/// $\mathcal Z_j(\varepsilon, \varepsilon)$, $j = 0..N$ (eq. 10, 14), in
/// stage order.
///
/// # Errors
/// [`Error::BadEps`] when a tightening $\varepsilon d_j$ (eq. 14) overflows
/// (an error, not a set with an infinite right-hand side);
/// [`Error::EmptySet`] for the first empty stage set.
fn stage_diagnostics(
    tightening: &Tightening,
    n_h: usize,
    eps: f64,
    tol: polytope::Tol,
) -> Result<Diagnostics> {
    if (0..=n_h).any(|j| !tightening.stage_rhs(j, eps, eps).is_all_finite()) {
        return Err(Error::BadEps { eps });
    }
    let mut diagnostics = Diagnostics::default();
    for j in 0..=n_h {
        diagnostics.checks.push(check_set(
            &tightening.stage_set(j, eps, eps),
            EmptyStage::Stage(j),
            tol,
        )?);
    }
    if let Some(e) = empty_error(&diagnostics) {
        return Err(e);
    }
    Ok(diagnostics)
}

/// The set $\Omega$ the terminal set is computed inside (eq. 13b):
/// $\mathcal Z_N(\varepsilon, \varepsilon)$, and with mixed rows also
/// their rows of stage $N$ under the terminal gain
/// ([`MixedTightening::terminal_rows`]).
///
/// # Errors
/// [`Error::MixedRowsTerminal`] for mixed rows with a terminal method
/// other than [`TerminalChoice::MaxRpiLqr`]; [`Error::MixedRowInfeasible`]
/// for a row that vanishes under the gain with a negative right-hand side.
fn terminal_constraints(
    tightening: &Tightening,
    mixed: &MixedTightening,
    opts: &TerminalOptions,
    gain: &Mat<f64>,
    eps: f64,
) -> Result<Polytope> {
    let z_n = tightening.stage_set(tightening.horizon(), eps, eps);
    if mixed.is_empty() {
        return Ok(z_n);
    }
    let method = match &opts.choice {
        TerminalChoice::MaxRpiLqr => None,
        TerminalChoice::MaxRci { .. } => Some("max-rci"),
        TerminalChoice::InsideOutGrowth => Some("inside-out growth"),
        TerminalChoice::Given(_) => Some("a given set"),
    };
    if let Some(method) = method {
        return Err(Error::MixedRowsTerminal { method });
    }
    let (rows, rhs) = mixed.terminal_rows(gain.as_ref(), eps);
    let keep: Vec<usize> = (0..rows.nrows())
        .filter(|&i| rows.row(i).iter().any(|v| v.abs() > polytope::Tol::DEFAULT.abs))
        .collect();
    if let Some(i) = (0..rows.nrows())
        .find(|i| !keep.contains(i) && rhs[*i].partial_cmp(&0.0).is_none_or(|o| o.is_lt()))
    {
        return Err(Error::MixedRowInfeasible { row: i, rhs: rhs[i] });
    }
    if !rhs.is_all_finite() {
        return Err(Error::BadEps { eps });
    }
    let a = Mat::from_fn(keep.len(), rows.ncols(), |i, j| rows[(keep[i], j)]);
    let b = faer::Col::from_fn(keep.len(), |i| rhs[keep[i]]);
    Ok(z_n.intersection(&Polytope::new(a, b)?))
}

/// With mixed rows, the emptiness check of Ω (eq. 13b: $\mathcal Z_N$ with
/// the mixed rows of stage `horizon` under the terminal gain), appended to
/// `diagnostics`: an empty Ω excludes the mode, as an empty stage set does,
/// instead of failing the invariant-set recursion.
///
/// # Errors
/// [`Error::EmptySet`] at [`EmptyStage::Mixed`]`(horizon)`; those of the
/// check's LP.
fn check_omega(
    omega: &Polytope,
    mixed: &MixedTightening,
    horizon: usize,
    tol: polytope::Tol,
    diagnostics: &mut Diagnostics,
) -> Result<()> {
    if mixed.is_empty() {
        return Ok(());
    }
    diagnostics.checks.push(check_set(omega, EmptyStage::Mixed(horizon), tol)?);
    empty_error(diagnostics).map_or(Ok(()), Err)
}

/// The terminal set of eq. (13) stored under the `cache`'s key, if any. A
/// record that is not a polytope of dimension `dim` (a corrupted cache
/// entry) is a miss.
fn cached_terminal(
    cache: Option<(&TerminalKey, &dyn TerminalStore)>,
    dim: usize,
) -> Option<TerminalSet> {
    cache
        .and_then(|(key, s)| s.load(key))
        .filter(|r| r.a.ncols() == dim)
        .and_then(|r| r.to_terminal_set().ok())
}

/// The terminal set $\mathcal C(\delta, \varepsilon)$ of eq. (13) computed by
/// `opts.choice` (each iteration and the verification reported as a
/// [`Phase`]), normalized through its [`TerminalRecord`] and stored back in
/// the `cache` (key and store, `None` when the set has no key or there is no
/// store): the set used is the one any store hands back.
///
/// # Errors
/// Those of the recursion; [`Error::EmptySet`] with `diagnostics` (and the
/// check of the recursion's first step, see [`recursion_emptied`]) when the
/// invariant recursion finds no set.
fn computed_terminal(
    problem: &TerminalProblem<'_>,
    opts: &TerminalOptions,
    tol: polytope::Tol,
    cache: Option<(&TerminalKey, &dyn TerminalStore)>,
    diagnostics: &mut Diagnostics,
    report: &mut dyn FnMut(Phase) -> Result<()>,
) -> Result<TerminalSet> {
    let mut cb = |iteration: usize, facets: usize| match report(if facets == usize::MAX {
        Phase::Verifying
    } else {
        Phase::Terminal { iteration, facets }
    }) {
        Ok(()) => ControlFlow::Continue(()),
        Err(_) => ControlFlow::Break(()),
    };
    let t = match crate::terminal::compute(problem, opts, tol, &mut cb) {
        Ok(t) => t,
        Err(Error::EmptySet { stage, cause, .. }) => {
            return Err(recursion_emptied(problem, stage, cause, tol, diagnostics)?);
        }
        Err(e) => return Err(e),
    };
    // The one normalization of every path (see `TerminalRecord`): the set
    // used is the one any store hands back.
    let record = TerminalRecord::of(&t);
    if let Some((key, s)) = cache {
        s.store(key, &record);
    }
    // The structure is a record of the computation, not of the set.
    Ok(TerminalSet { structure: t.structure, ..record.to_terminal_set()? })
}

/// The tightening with the terminal set attached (eq. 12), after the
/// emptiness checks of the invariant set $\mathcal C$ and of the terminal
/// set $\mathcal Z_f(\varepsilon, \varepsilon)$, appended to `diagnostics`.
///
/// # Errors
/// [`Error::EmptySet`] when a set of `diagnostics` is empty; those of the
/// checks and of [`Tightening::with_terminal`].
fn with_terminal_checked(
    tightening: Tightening,
    terminal: &TerminalSet,
    eps: f64,
    tol: polytope::Tol,
    diagnostics: &mut Diagnostics,
) -> Result<Tightening> {
    diagnostics.checks.push(check_set(&terminal.set, EmptyStage::Invariant, tol)?);
    let tightening = tightening.with_terminal(&terminal.set)?;
    diagnostics.checks.push(check_set(
        &tightening.terminal_set(eps, eps),
        EmptyStage::Terminal,
        tol,
    )?);
    if let Some(e) = empty_error(diagnostics) {
        return Err(e);
    }
    Ok(tightening)
}

/// The [`Error::EmptySet`] of an invariant recursion that found no terminal
/// set, with `diagnostics` and the check of its first step
/// $\mathcal Z_N \ominus L_N \hat F \widehat{\mathcal W}(\varepsilon,
/// \varepsilon)$: a row is named when that step is already empty; a set
/// emptied by a later iteration has no single row to blame (and no LP depth
/// of its own), and keeps the recursion's `cause`.
///
/// # Errors
/// Those of the Pontryagin difference and of the check of the first step.
fn recursion_emptied(
    problem: &TerminalProblem<'_>,
    stage: EmptyStage,
    cause: EmptyCause,
    tol: polytope::Tol,
    diagnostics: &mut Diagnostics,
) -> Result<Error> {
    let first_step = problem.z_n.pontryagin_difference(&*problem.w)?;
    let mut check = check_set(&first_step, stage, tol)?;
    let cause = match &check.conflict {
        Some(c) if check.empty => EmptyCause::Conflict(c.clone()),
        // Emptied by a later iteration: no single row to blame, and no LP
        // depth of the set itself.
        _ => {
            check.empty = true;
            check.depth = f64::INFINITY;
            check.worst_rows.clear();
            check.conflict = None;
            cause
        }
    };
    diagnostics.checks.push(check);
    Ok(Error::EmptySet { stage, cause, diagnostics: Box::new(std::mem::take(diagnostics)) })
}

/// What [`ModeData::build`] is doing, for progress displays.
#[derive(Debug, Clone, PartialEq)]
pub struct Progress {
    /// δ of the mode.
    pub delay: f64,
    /// ε of the mode.
    pub eps: f64,
    /// The current phase.
    pub phase: Phase,
}

/// A phase of [`ModeData::build`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum Phase {
    /// Discretization, gains, tightening and stage diagnostics.
    Setup,
    /// The terminal set was found in the store.
    TerminalCached,
    /// One iteration of a terminal-set recursion.
    Terminal {
        /// Iteration count so far.
        iteration: usize,
        /// Rows of the current iterate.
        facets: usize,
    },
    /// Verifying the terminal set.
    Verifying,
    /// Finished.
    Done,
}

impl Phase {
    /// The phase's name, the one every front uses (`"setup"`,
    /// `"terminal-cached"`, `"terminal"`, `"verifying"`, `"done"`).
    pub fn as_str(&self) -> &'static str {
        match self {
            Phase::Setup => "setup",
            Phase::TerminalCached => "terminal-cached",
            Phase::Terminal { .. } => "terminal",
            Phase::Verifying => "verifying",
            Phase::Done => "done",
        }
    }
}

/// What the phase is doing, in words (`"terminal set: iteration 3, 42
/// facets"`), as progress lines print it.
impl std::fmt::Display for Phase {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Phase::Setup => f.write_str("gains and tightening"),
            Phase::TerminalCached => f.write_str("terminal set from cache"),
            Phase::Terminal { iteration, facets } => {
                write!(f, "terminal set: iteration {iteration}, {facets} facets")
            }
            Phase::Verifying => f.write_str("verifying the terminal set"),
            Phase::Done => f.write_str("done"),
        }
    }
}

/// The offline data of one mode (δ, ε).
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct ModeData {
    delay: f64,
    eps: f64,
    delayed: DelayedLti,
    expanded: ExpandedLti,
    #[serde(with = "polytope::serde_faer::mats")]
    gains: Vec<Mat<f64>>,
    #[serde(with = "polytope::serde_faer::mat")]
    terminal_gain: Mat<f64>,
    #[serde(with = "polytope::serde_faer::mats")]
    ls: Vec<Mat<f64>>,
    tightening: Tightening,
    mixed: MixedTightening,
    terminal: TerminalSet,
    key: Option<TerminalKey>,
    diagnostics: Diagnostics,
    tol: polytope::Tol,
    /// Not serialized (a wall-clock time would make equal tables differ
    /// byte for byte): zero for data read from a file.
    #[serde(skip)]
    build_time: Duration,
}

impl ModeData {
    /// Computes everything about mode `(delay, eps)` that does not depend on
    /// the current mode $(\delta_k, \varepsilon_k)$.
    ///
    /// # Algorithm
    /// Eq. (2) and (8) for the models; $K_j$ from `cfg.feedback` and $L_j$ by
    /// eq. (11); the tightening vectors of eq. (10)/(14); emptiness checks of
    /// $\mathcal Z_j(\varepsilon, \varepsilon)$, $j = 0..N$; the terminal set
    /// of eq. (13) from `store` or by `cfg.terminal.choice`, stored back;
    /// then eq. (12) and the emptiness checks of $\mathcal C$ and
    /// $\mathcal Z_f(\varepsilon, \varepsilon)$.
    ///
    /// # Errors
    /// Besides the errors of the parts: [`Error::EmptySet`] when a stage set,
    /// the invariant set or the terminal set is empty. This variant is the
    /// crate's answer to "this mode can never be feasible": it carries the
    /// stage, the rows of its Farkas certificate and the full [`Diagnostics`], and callers
    /// turn it into an exclusion of the mode. No `ModeData` ever holds an
    /// empty set.
    pub fn build(
        cfg: &RmpcConfig,
        delay: f64,
        eps: f64,
        store: Option<&dyn TerminalStore>,
        on_progress: &mut dyn FnMut(&Progress) -> ControlFlow<()>,
    ) -> Result<ModeData> {
        let ball = ErrorShape::Ball(cfg.error_norm);
        Self::build_with_shape(cfg, delay, eps, &ball, store, on_progress)
    }

    /// [`ModeData::build`] for the error set $\mathcal E(\varepsilon) =
    /// \varepsilon\bar{\mathcal E}$ with the unit shape `shape` (a box, a
    /// weighted ball, a polytope; [`ErrorShape::Ball`] of `cfg.error_norm`
    /// is [`ModeData::build`], bit for bit). Every tightening (eq. 10, 12,
    /// 14), $\widehat{\mathcal W}(\varepsilon, \varepsilon)$ of the
    /// terminal set (eq. 13) and its cache key use the shape's support
    /// function.
    ///
    /// # Errors
    /// As [`ModeData::build`]; [`Error::BadErrorShape`] for a shape that
    /// fails [`ErrorShape::validate`].
    pub fn build_with_shape(
        cfg: &RmpcConfig,
        delay: f64,
        eps: f64,
        shape: &ErrorShape,
        store: Option<&dyn TerminalStore>,
        on_progress: &mut dyn FnMut(&Progress) -> ControlFlow<()>,
    ) -> Result<ModeData> {
        let start = std::time::Instant::now();
        cfg.validate()?;
        shape.validate(cfg.plant.nx())?;
        if !(eps.is_finite() && eps >= 0.0) {
            return Err(Error::BadEps { eps });
        }
        let progress = |phase| Progress { delay, eps, phase };
        let mut report = |phase: Phase| match on_progress(&progress(phase)) {
            ControlFlow::Continue(()) => Ok(()),
            ControlFlow::Break(()) => Err(Error::Cancelled),
        };
        report(Phase::Setup)?;
        let delayed = cfg.plant.delayed(cfg.period, delay)?;
        let expanded = ExpandedLti::new(&delayed);
        let n_h = cfg.horizon;
        let (gains, terminal_gain) = candidate_gains(&cfg.feedback, &expanded, n_h)?;
        let ls = transition_matrices(expanded.a_hat.as_ref(), expanded.b_hat.as_ref(), &gains);
        let tightening = Tightening::new(
            &cfg.constraints,
            delayed.a.as_ref(),
            expanded.f_hat.as_ref(),
            &ls,
            cfg.disturbance.clone(),
            shape.clone(),
        )?;
        let tol = cfg.tol;
        let mut diagnostics = stage_diagnostics(&tightening, n_h, eps, tol)?;
        let inputs = MixedInputs {
            a: delayed.a.as_ref(),
            f_hat: expanded.f_hat.as_ref(),
            ls: &ls,
            gains: &gains,
        };
        let mixed = MixedTightening::new(&cfg.mixed, &inputs, &cfg.disturbance, shape)?;
        let z_n = terminal_constraints(&tightening, &mixed, &cfg.terminal, &terminal_gain, eps)?;
        check_omega(&z_n, &mixed, tightening.horizon(), tol, &mut diagnostics)?;
        let w_hat = tightening.w_hat(eps, eps)?;
        let key = KeyInputs {
            a_hat: expanded.a_hat.as_ref(),
            b_hat: expanded.b_hat.as_ref(),
            lf_n: tightening.lf_n(),
            a: delayed.a.as_ref(),
            w: &*cfg.disturbance,
            shape,
            eps,
            z_n: &z_n,
            gain: terminal_gain.as_ref(),
            opts: &cfg.terminal,
            tol,
        }
        .key();
        let cache = key.as_ref().zip(store);
        let terminal = match cached_terminal(cache, z_n.dim()) {
            Some(t) => {
                report(Phase::TerminalCached)?;
                t
            }
            None => {
                let w = Arc::new(LinearMap::new(tightening.lf_n().to_owned(), w_hat));
                let (a_hat, b_hat) = (expanded.a_hat.as_ref(), expanded.b_hat.as_ref());
                let gain = terminal_gain.as_ref();
                let problem = TerminalProblem { a_hat, b_hat, w, z_n: &z_n, gain };
                let opts = &cfg.terminal;
                computed_terminal(&problem, opts, tol, cache, &mut diagnostics, &mut report)?
            }
        };
        let tightening = with_terminal_checked(tightening, &terminal, eps, tol, &mut diagnostics)?;
        report(Phase::Done)?;
        Ok(ModeData {
            delay,
            eps,
            delayed,
            expanded,
            gains,
            terminal_gain,
            ls,
            tightening,
            mixed,
            terminal,
            key,
            diagnostics,
            tol,
            build_time: start.elapsed(),
        })
    }

    /// Checks that every matrix and vector of deserialized data has the
    /// shape the online step indexes it with (models, gains, $L_j$,
    /// tightening vectors, terminal set), so that a mode read from a file
    /// cannot make a step index out of bounds.
    ///
    /// # Errors
    /// [`Error::Shape`] naming the first inconsistent part.
    pub fn check_shapes(&self) -> Result<()> {
        let (nx, nu) = (self.delayed.a.nrows(), self.delayed.b1.ncols());
        let nz = nx.saturating_add(nu);
        let n_h = self.ls.len().saturating_sub(1);
        let mut checks: Vec<(&'static str, usize, usize)> = vec![
            ("A columns", self.delayed.a.ncols(), nx),
            ("B1 rows", self.delayed.b1.nrows(), nx),
            ("B2 rows", self.delayed.b2.nrows(), nx),
            ("B2 columns", self.delayed.b2.ncols(), nu),
            ("Â rows", self.expanded.a_hat.nrows(), nz),
            ("Â columns", self.expanded.a_hat.ncols(), nz),
            ("B̂ rows", self.expanded.b_hat.nrows(), nz),
            ("B̂ columns", self.expanded.b_hat.ncols(), nu),
            ("F̂ rows", self.expanded.f_hat.nrows(), nz),
            ("F̂ columns", self.expanded.f_hat.ncols(), nx),
            ("L_j count (N + 1 ≥ 2)", self.ls.len().max(1), n_h.max(1).saturating_add(1)),
            ("gain count", self.gains.len(), n_h),
            ("terminal gain rows", self.terminal_gain.nrows(), nu),
            ("terminal gain columns", self.terminal_gain.ncols(), nz),
            ("tightening horizon", self.tightening.horizon_len(), n_h.saturating_add(1)),
            ("terminal set dimension", self.terminal.set.dim(), nz),
        ];
        for k in &self.gains {
            checks.push(("gain rows", k.nrows(), nu));
            checks.push(("gain columns", k.ncols(), nz));
        }
        for l in &self.ls {
            checks.push(("L_j rows", l.nrows(), nz));
            checks.push(("L_j columns", l.ncols(), nz));
        }
        for (what, found, expected) in checks {
            if found != expected {
                return Err(Error::Shape { what, expected, found });
            }
        }
        self.tightening.check_shapes(nz)?;
        self.mixed.check_shapes(nz, nu, n_h.saturating_add(1))
    }

    /// δ.
    pub fn delay(&self) -> f64 {
        self.delay
    }
    /// ε, the scale of the error set $\mathcal E(\varepsilon) =
    /// \varepsilon\bar{\mathcal E}$.
    pub fn eps(&self) -> f64 {
        self.eps
    }
    /// The unit error set $\bar{\mathcal E}$ of the mode.
    pub fn shape(&self) -> &ErrorShape {
        self.tightening.shape()
    }
    /// The delayed model (eq. 2).
    pub fn delayed(&self) -> &DelayedLti {
        &self.delayed
    }
    /// The expanded model (eq. 8).
    pub fn expanded(&self) -> &ExpandedLti {
        &self.expanded
    }
    /// $K_0, …, K_{N-1}$.
    pub fn gains(&self) -> &[Mat<f64>] {
        &self.gains
    }
    /// The time-invariant gain used for the LQR RPI terminal set and its
    /// control law (the LQR gain, the given gain, or the last of a sequence).
    pub fn terminal_gain(&self) -> MatRef<'_, f64> {
        self.terminal_gain.as_ref()
    }
    /// $L_j$, $j = 0..N$.
    ///
    /// # Panics
    /// If `j > N`.
    #[track_caller]
    pub fn l(&self, j: usize) -> MatRef<'_, f64> {
        self.ls[j].as_ref()
    }
    /// The horizon N.
    pub fn horizon(&self) -> usize {
        self.ls.len() - 1
    }
    /// The tightening vectors, with the terminal set attached.
    pub fn tightening(&self) -> &Tightening {
        &self.tightening
    }
    /// The tightening of the mixed rows ([`RmpcConfig::mixed`]; no rows
    /// when there are none).
    pub fn mixed(&self) -> &MixedTightening {
        &self.mixed
    }
    /// The coefficients $g_j$ ($j = 0..N$, in columns) of $\varepsilon_k$
    /// of the mixed rows for a current mode whose unit error set is
    /// `shape_k` (as [`Tightening::g_for`] for the rows of $\mathcal Z$).
    ///
    /// # Errors
    /// Those of [`ErrorShape::support`].
    pub(crate) fn mixed_g_for(&self, shape_k: &ErrorShape) -> Result<Mat<f64>> {
        let inputs = MixedInputs {
            a: self.delayed.a.as_ref(),
            f_hat: self.expanded.f_hat.as_ref(),
            ls: &self.ls,
            gains: &self.gains,
        };
        MixedTightening::g_columns(self.mixed.rows(), &inputs, shape_k)
    }
    /// The terminal invariant set and how it was computed.
    pub fn terminal(&self) -> &TerminalSet {
        &self.terminal
    }
    /// The cache key of the terminal set (`None` for a disturbance set
    /// without a data form, whose terminal sets are not cached).
    pub fn terminal_key(&self) -> Option<&TerminalKey> {
        self.key.as_ref()
    }
    /// Emptiness diagnostics (all sets are non-empty in a built mode).
    pub fn diagnostics(&self) -> &Diagnostics {
        &self.diagnostics
    }
    /// The tolerance the mode was built with.
    pub fn tol(&self) -> polytope::Tol {
        self.tol
    }
    /// Wall time of [`ModeData::build`] (zero for data read from a tables
    /// file: timings are not stored, so that equal tables are equal bytes).
    pub fn build_time(&self) -> Duration {
        self.build_time
    }
}
