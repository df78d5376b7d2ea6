//! Closed-loop experiments of a scenario: Algorithm 1 and the fixed-mode
//! baselines.
//!
//! This module owns [`simulate`], which builds the controllers of a
//! [`Scenario`] (offline data per mode: gains, tightening, terminal sets),
//! runs Algorithm 1 and every fixed-mode baseline that is feasible at step 0
//! on the same random stream, and returns a [`Trace`].

use crate::closed_loop::{ControllerId, Run};
use crate::scenario::Scenario;

/// Why a fixed-mode baseline was not run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SkipReason {
    /// The mode's offline sets are empty (see the offline report).
    Excluded,
    /// $\mathbb P_{\delta,\varepsilon}(\hat x_0, \delta_0, \varepsilon_0, u_{-1})$
    /// is infeasible, so Theorem 1 gives no guarantee.
    InfeasibleAtStart,
}

/// A controller that was not run, and why.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Skipped {
    /// The controller.
    pub controller: ControllerId,
    /// Why.
    pub reason: SkipReason,
}

/// The result of [`simulate`].
#[derive(Debug, Clone)]
pub struct Trace {
    /// The scenario that was run (with any overrides of the options applied).
    pub scenario: Scenario,
    /// One run per controller, Algorithm 1 first.
    pub runs: Vec<Run>,
    /// Controllers that were not run.
    pub skipped: Vec<Skipped>,
}

impl Trace {
    /// The run of a controller.
    pub fn run(&self, id: ControllerId) -> Option<&Run> {
        self.runs.iter().find(|r| r.controller == id)
    }
}
