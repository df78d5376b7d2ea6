//! Typed errors of the `anytime` crate.

use mpc::EmptyStage;

/// A mode removed at construction because one of its sets is empty, so that
/// no problem $\mathbb P_{\delta,\varepsilon}$ of that mode can be feasible.
#[derive(Debug, Clone, PartialEq)]
pub struct Exclusion {
    /// Index of the mode in the table.
    pub mode: usize,
    /// The first empty set.
    pub stage: EmptyStage,
    /// The most violated row of that set.
    pub row: usize,
    /// By how much it is violated at the least-violating point.
    pub violation: f64,
}

/// Errors of the `anytime` crate.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The mode table is empty.
    #[error("the mode table is empty")]
    NoModes,
    /// A mode has a value outside its range.
    #[error("modes[{index}].{field} = {value} is invalid: {reason}")]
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
    /// α is negative or not finite.
    #[error("alpha = {alpha} must be finite and non-negative")]
    BadAlpha {
        /// The value found.
        alpha: f64,
    },
    /// The initial mode index is not in the table.
    #[error("initial mode {index} is out of range (the table has {modes} modes)")]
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
    /// Every mode has an empty tightened or terminal set.
    #[error("every mode is excluded (first: mode {} at {})", .exclusions[0].mode, .exclusions[0].stage)]
    AllModesExcluded {
        /// Why, per mode.
        exclusions: Vec<Exclusion>,
    },
    /// The dual active-set backend could not be set up for a mode pair.
    #[error("mode {mode}: {source}")]
    Dual {
        /// The candidate mode of the pair.
        mode: usize,
        /// The failure.
        #[source]
        source: mpc::DualSetupError,
    },
    /// An offline computation failed.
    #[error("mode {mode}: {source}")]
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
