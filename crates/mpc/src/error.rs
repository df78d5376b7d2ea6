//! Typed errors of the `mpc` crate.
//!
//! This module owns [`Error`], the one failure type of the crate. Answers
//! (infeasible or unbounded QPs, a rejected initial state) are not errors:
//! they come back as [`crate::QpStatus`] values.

use crate::diagnostics::{Conflict, Diagnostics, EmptyCause, EmptyStage};

/// Errors of the `mpc` crate.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A matrix or vector handed to a constructor has a NaN or infinite entry.
    #[error("{what} has a non-finite entry at ({row}, {col})")]
    NonFinite {
        /// Which argument (`"A_c"`, `"Q"`, …).
        what: &'static str,
        /// Row of the entry.
        row: usize,
        /// Column of the entry (0 for vectors).
        col: usize,
    },
    /// Arguments have inconsistent shapes.
    #[error("{what}: expected {expected}, found {found}")]
    Shape {
        /// Which argument and which of its sizes.
        what: &'static str,
        /// Expected size.
        expected: usize,
        /// Size found.
        found: usize,
    },
    /// The sampling period is not a positive finite number.
    #[error("the sampling period must be positive and finite, found {period}")]
    BadPeriod {
        /// The value found.
        period: f64,
    },
    /// The actuation delay is outside `[0, T]`.
    #[error("the delay must lie in [0, {period}], found {delay}")]
    BadDelay {
        /// The value found.
        delay: f64,
        /// The sampling period.
        period: f64,
    },
    /// A delay that a plant given in discrete time cannot represent: its
    /// sampled $(A, B)$ fixes the input over the whole period, so only
    /// $\delta = 0$ (the new input from the sampling instant) and
    /// $\delta = T$ (the new input one period late) are exact.
    #[error(
        "a discrete-time plant admits only the delays 0 and the period {period} (the input \
         applied at the sampling instant or one period late), found {delay}"
    )]
    DiscreteDelay {
        /// The value found.
        delay: f64,
        /// The sampling period.
        period: f64,
    },
    /// An error bound ε is negative or not finite.
    #[error("the error bound must be non-negative and finite, found {eps}")]
    BadEps {
        /// The value found.
        eps: f64,
    },
    /// The shape of an error set $\bar{\mathcal E}$ is unusable.
    #[error("error set: {0}")]
    BadErrorShape(ShapeProblem),
    /// A parameter of a terminal set for tracking (λ of
    /// [`crate::TrackingTerminalSet::build`], σ of
    /// [`crate::TrackingTerminalSet::product`]) is not in $(0, 1)$.
    #[error("the {what} of the terminal set for tracking must lie in (0, 1), found {value}")]
    BadTrackingParameter {
        /// "λ" or "σ".
        what: &'static str,
        /// The value given.
        value: f64,
    },
    /// The MPC horizon is zero.
    #[error("the horizon must be at least 1")]
    ZeroHorizon,
    /// A weight that must be symmetric positive (semi)definite is not.
    #[error("{what} is not {requirement}")]
    NotDefinite {
        /// Which weight (`"Q"`, `"R"`).
        what: &'static str,
        /// `"positive definite"` or `"positive semidefinite"`.
        requirement: &'static str,
    },
    /// The Riccati solver stopped before reaching the requested accuracy.
    #[error("DARE did not converge in {iterations} iterations (residual {residual:e})")]
    DareNotConverged {
        /// Iterations performed.
        iterations: usize,
        /// Relative residual of the last iterate.
        residual: f64,
    },
    /// The pair (A, B) is not stabilizable (or the Riccati iteration diverged,
    /// or the resulting closed loop is not Schur stable).
    #[error("(A, B) is not stabilizable: closed-loop spectral radius {spectral_radius}")]
    NotStabilizable {
        /// Spectral radius of the closed loop from the last iterate
        /// (`+∞` when the iteration diverged).
        spectral_radius: f64,
    },
    /// An eigenvalue computation failed.
    #[error("eigenvalue computation failed")]
    Eigen,
    /// The disturbance set has a non-finite support value (unbounded or
    /// empty W) in a direction the tightening needs.
    #[error(
        "the disturbance set has support {value} in a tightening direction (stage {stage}, row {row})"
    )]
    BadDisturbance {
        /// Stage j of the recursion.
        stage: usize,
        /// Constraint row.
        row: usize,
        /// The support value found.
        value: f64,
    },
    /// A tightened constraint set or the terminal set of a mode is empty.
    /// [`crate::ModeData::build`] returns this instead of a mode that could
    /// never be feasible; callers turn it into an exclusion of the mode.
    #[error("the {stage} set is empty: {cause}")]
    EmptySet {
        /// Which set: a stage `Z_j(ε, ε)`, the terminal set `C` or `Z_f(ε, ε)`.
        stage: EmptyStage,
        /// What showed it empty: a violated row of its H-representation, or
        /// an invariant-set recursion that ended with the empty set.
        cause: EmptyCause,
        /// The full per-stage diagnostics of the mode.
        diagnostics: Box<Diagnostics>,
    },
    /// A progress callback asked to stop.
    #[error("cancelled")]
    Cancelled,
    /// Mixed rows (rate limits, outputs with feedthrough) need the terminal
    /// set's control law to be the terminal gain, so that the rows of stage
    /// N hold on the terminal set (see [`crate::mixed`]); another method was
    /// asked.
    #[error(
        "rate limits and mixed state-input rows need the terminal method max-rpi-lqr \
         (the rows must hold under the terminal control law), found {method}"
    )]
    MixedRowsTerminal {
        /// The method asked for.
        method: &'static str,
    },
    /// A mixed row is $0 \le b$ with $b < 0$ on the terminal set under the
    /// terminal gain: no terminal set can meet it.
    #[error("mixed row {row} cannot hold under the terminal gain at stage N (0 ≤ {rhs})")]
    MixedRowInfeasible {
        /// The row (0-based, in the order of [`crate::MixedRows`]).
        row: usize,
        /// Its right-hand side at stage N.
        rhs: f64,
    },
    /// The terminal-set computation did not produce a usable invariant set
    /// (the requested method did not converge and no fallback was allowed).
    #[error("terminal set: {method:?} did not converge in {iterations} iterations")]
    TerminalNotConverged {
        /// The recursion that failed to converge: [`crate::TerminalMethod::MaxRci`]
        /// for the outside-in iteration, [`crate::TerminalMethod::MaxRpiLqr`]
        /// for Gilbert–Tan.
        method: crate::terminal::method::TerminalMethod,
        /// Iterations performed.
        iterations: usize,
    },
    /// A feedback sequence has the wrong length.
    #[error("feedback sequence: expected {expected} gains, found {found}")]
    FeedbackLength {
        /// Horizon N.
        expected: usize,
        /// Length found.
        found: usize,
    },
    /// An LP solved by this crate failed.
    #[error("LP failed with status {status:?}")]
    Lp {
        /// The LP's final status.
        status: polytope::LpStatus,
    },
    /// A set operation failed.
    #[error(transparent)]
    Polytope(#[from] polytope::Error),
    /// A support-function evaluation failed.
    #[error(transparent)]
    Support(#[from] polytope::SupportError),
    /// The invariant-set computation failed.
    #[error(transparent)]
    Invariant(#[from] invariant::Error),
    /// Clarabel refused the problem data.
    #[error("clarabel rejected the QP data")]
    Clarabel,
}

/// What makes an error shape ([`crate::ErrorShape`]) unusable, in the words of its data.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ShapeProblem {
    /// The shape has the wrong number of states.
    #[error("expected {expected} entries (one per state), found {found}")]
    Dimension {
        /// The number of states n.
        expected: usize,
        /// The number found.
        found: usize,
    },
    /// A radius or weight is negative, zero where it must be positive, or
    /// not finite.
    #[error("entry {index} is {value}: {requirement}")]
    Entry {
        /// Which entry (0-based state index).
        index: usize,
        /// The value found.
        value: f64,
        /// What the entry must be.
        requirement: &'static str,
    },
    /// A polytope row excludes the origin.
    #[error("row {row} has right-hand side {value} < 0: the error set must contain the origin")]
    Origin {
        /// The row of the polytope.
        row: usize,
        /// Its right-hand side.
        value: f64,
    },
    /// The polytope is unbounded or its boundedness could not be decided.
    #[error("the polytope is not bounded (an error set must be compact)")]
    Unbounded,
}

impl From<polytope::LpStatus> for Error {
    /// A failed LP of this crate ([`Error::Lp`]).
    fn from(status: polytope::LpStatus) -> Self {
        Error::Lp { status }
    }
}

/// The [`Error::EmptySet`] for the first empty set of `d`, if any.
pub(crate) fn empty_error(d: &Diagnostics) -> Option<Error> {
    let c = d.first_empty()?;
    let conflict = c.conflict.clone().unwrap_or(Conflict {
        rows: Vec::new(),
        depth: c.depth,
        irreducible: false,
    });
    Some(Error::EmptySet {
        stage: c.stage,
        cause: EmptyCause::Conflict(conflict),
        diagnostics: Box::new(d.clone()),
    })
}

/// Convenience alias.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Returns the first non-finite entry of `m` as an error.
pub(crate) fn check_finite(what: &'static str, m: faer::MatRef<'_, f64>) -> Result<()> {
    for j in 0..m.ncols() {
        for i in 0..m.nrows() {
            if !m[(i, j)].is_finite() {
                return Err(Error::NonFinite { what, row: i, col: j });
            }
        }
    }
    Ok(())
}
