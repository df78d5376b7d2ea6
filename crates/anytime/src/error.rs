//! Typed errors of the `anytime` crate.

use mpc::{Diagnostics, EmptyCause, EmptyStage};

/// A mode removed offline because one of its sets is empty, so that no
/// problem $\mathbb P_{\delta,\varepsilon}$ of that mode can be feasible.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[non_exhaustive]
pub struct Exclusion {
    /// Index of the mode in the table (0-based).
    pub mode: usize,
    /// The first empty set.
    pub stage: EmptyStage,
    /// What showed it empty.
    pub cause: EmptyCause,
    /// The emptiness checks of every set of the mode.
    pub diagnostics: Diagnostics,
}

/// The message of `e` followed by each of its sources, `": "`-separated
/// (`a: b: c`): how every front (the `rmpc` command line, the C ABI's
/// `rmpc_last_error`, Python's exceptions) words an error.
///
/// # Example
/// ```
/// let io = std::io::Error::other("disk full");
/// let e = anytime::ArtifactError::Io { path: "t.rmpc".into(), source: io };
/// assert!(anytime::error_chain(&e).ends_with(": disk full"));
/// ```
pub fn error_chain(e: &dyn std::error::Error) -> String {
    let mut msg = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        msg.push_str(": ");
        msg.push_str(&c.to_string());
        cause = c.source();
    }
    msg
}

/// Errors of the `anytime` crate.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The mode table is empty.
    #[error("the mode table is empty")]
    NoModes,
    /// A mode has a value outside its range.
    #[error("mode {}: {field} = {value} {reason}", .index + 1)]
    BadMode {
        /// Index of the mode.
        index: usize,
        /// `"delay"`, `"eps"` or `"penalty"`.
        field: &'static str,
        /// The value found.
        value: f64,
        /// What is required.
        reason: &'static str,
    },
    /// A mode's error shape is unusable (wrong number of states, a bad
    /// radius or weight, a polytope that is unbounded or misses the origin).
    #[error("mode {}: error set", .index + 1)]
    BadErrorShape {
        /// Index of the mode.
        index: usize,
        /// What is wrong with the shape ([`mpc::Error::BadErrorShape`]).
        #[source]
        source: mpc::Error,
    },
    /// α is negative or not finite.
    #[error("alpha = {alpha} must be finite and non-negative")]
    BadAlpha {
        /// The value found.
        alpha: f64,
    },
    /// The initial mode index is not in the table.
    #[error("mode {} is out of range (the table has {modes} modes)", .index + 1)]
    InitialModeOutOfRange {
        /// The index given.
        index: usize,
        /// Number of modes.
        modes: usize,
    },
    /// `u_prev` has the wrong length or a non-finite entry.
    #[error("u_prev must have {expected} finite entries")]
    BadInitialInput {
        /// Expected length.
        expected: usize,
    },
    /// The operating point of a set-point is unusable (dimensions, a
    /// non-finite entry, not a steady state of every mode's model).
    #[error("operating point (x_s, u_s) {reason}")]
    BadOperatingPoint {
        /// Why.
        reason: String,
    },
    /// Every mode has an empty tightened or terminal set.
    #[error("every mode is excluded (first: mode {} at {})", .exclusions[0].mode + 1, .exclusions[0].stage)]
    AllModesExcluded {
        /// Why, per mode.
        exclusions: Vec<Exclusion>,
    },
    /// The progress callback asked to stop.
    #[error("cancelled")]
    Cancelled,
    /// A selection rule has a parameter out of range.
    #[error("selection rule: {reason}")]
    BadSelection {
        /// Why.
        reason: String,
    },
    /// A solver time budget that is not a finite, positive number of
    /// seconds a `Duration` can hold ([`crate::SolverLimits::new`]).
    #[error("time_budget = {seconds} s must be a finite, positive number of seconds")]
    BadTimeBudget {
        /// The value found (seconds).
        seconds: f64,
    },
    /// A fixed-mode controller was asked for a mode excluded offline.
    #[error("mode {} was excluded offline (one of its sets is empty)", .mode + 1)]
    ModeExcluded {
        /// The mode (0-based).
        mode: usize,
    },
    /// The dual active-set backend could not be set up for a mode pair.
    #[error("mode {}: QP solver set-up", .mode + 1)]
    Dual {
        /// The candidate mode of the pair.
        mode: usize,
        /// The failure.
        #[source]
        source: mpc::DualSetupError,
    },
    /// An offline computation failed.
    #[error("mode {}: offline data", .mode + 1)]
    Mpc {
        /// The mode whose data failed.
        mode: usize,
        /// The failure.
        #[source]
        source: mpc::Error,
    },
}

/// Convenience alias.
pub type Result<T, E = Error> = std::result::Result<T, E>;
