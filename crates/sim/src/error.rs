//! The error type of the `sim` crate.

use crate::output::OutputError;
#[cfg(feature = "plots")]
use crate::plot::PlotError;
use crate::scenario::ScenarioError;

/// Errors of the `sim` crate.
///
/// Messages name only their own layer; the cause is the error's
/// [`source`](std::error::Error::source), so that printing the chain (as
/// `rmpc` does, `{:#}` with anyhow) shows every cause exactly once.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The scenario is invalid.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The robust MPC setup failed.
    #[error("robust MPC set-up")]
    Mpc(#[from] mpc::Error),
    /// Building or running a controller failed (including "every mode is
    /// excluded", which carries the exclusions).
    #[error("controller")]
    Anytime(#[from] anytime::Error),
    /// Writing or reading a tables file failed.
    #[error("tables file")]
    Artifact(#[from] anytime::ArtifactError),
    /// A set operation failed.
    #[error("set operation")]
    Polytope(#[from] polytope::Error),
    /// Writing an output failed.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// No mode's problem is feasible at the first estimate, the premise of
    /// Theorem 2 (under [`crate::InfeasibleStart::Fail`]; run anyway with
    /// [`crate::InfeasibleStart::Allow`]).
    #[error(
        "infeasible start: no mode's problem is feasible at x0 (the premise of Theorem 2); \
         closest is mode {}: {}. Move x0 or u_prev inside the feasible region, \
         or run anyway with `--allow-infeasible-start`",
        .mode + 1,
        .detail.describe(.names)
    )]
    InfeasibleStart {
        /// The mode (0-based) whose problem is closest to feasible.
        mode: usize,
        /// Its constraint that cannot be met.
        detail: mpc::Infeasibility,
        /// The scenario's names of the states and inputs (the message names
        /// the constraint by its meaning, [`mpc::Infeasibility::describe`]).
        /// (Boxed: the error stays small.)
        names: Box<mpc::Names>,
    },
    /// Drawing a figure failed.
    #[cfg(feature = "plots")]
    #[error(transparent)]
    Plot(#[from] PlotError),
}

#[cfg(test)]
mod tests;
