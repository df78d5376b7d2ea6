//! What a run produced: [`Trace`] and the outcome of each controller.
//!
//! This module owns the result of
//! [`Experiment::run`](crate::Experiment::run): one [`Run`] per controller
//! that ran, the controllers that did not ([`Skipped`], with a
//! [`SkipReason`]), the modes excluded offline, and per controller of the
//! plan, in plan order, an [`Entry`] (its spec, wall time and where its
//! outcome is). It is a leaf of the crate's run path: [`crate::metrics`],
//! [`crate::output`] and the figures read it without depending on the fronts.

use std::time::Duration;

use anytime::{Calibration, Exclusion};

use crate::closed_loop::{ControllerId, Run};
use crate::plan::ControllerSpec;
use crate::scenario::Scenario;

/// Why a controller was not run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SkipReason {
    /// The mode's offline sets are empty (see the offline report).
    Excluded,
    /// $\mathbb P_{\delta,\varepsilon}(\hat x_0, \delta_0, \varepsilon_0, u_{-1})$
    /// is infeasible, so Theorem 1 gives no guarantee: the run stopped at
    /// step 0.
    InfeasibleAtStart,
}

impl SkipReason {
    /// The reason's name, the one every output uses (`"excluded"`,
    /// `"infeasible-at-start"`).
    pub fn as_str(self) -> &'static str {
        match self {
            SkipReason::Excluded => "excluded",
            SkipReason::InfeasibleAtStart => "infeasible-at-start",
        }
    }
}

/// A controller that was not run, and why.
#[derive(Debug, Clone, PartialEq)]
pub struct Skipped {
    /// The controller.
    pub controller: ControllerId,
    /// Why.
    pub reason: SkipReason,
    /// For [`SkipReason::InfeasibleAtStart`]: the mode (0-based) whose
    /// problem is closest to feasible at the first estimate, and its
    /// constraint that cannot be met (`None` if the diagnosis failed).
    pub closest: Option<(usize, mpc::Infeasibility)>,
}

impl Skipped {
    /// The constraint that cannot be met at the first estimate.
    pub fn detail(&self) -> Option<&mpc::Infeasibility> {
        self.closest.as_ref().map(|(_, d)| d)
    }
}

/// What became of one controller of a run.
#[derive(Debug, Clone)]
pub enum Outcome {
    /// It ran (from an infeasible first step if `infeasible_start`, on
    /// request).
    Ran {
        /// The run.
        run: Run,
        /// Whether its first step was infeasible.
        infeasible_start: bool,
    },
    /// It was not run, or stopped at step 0.
    Skipped(Skipped),
}

/// Where the outcome of an [`Entry`] is in its [`Trace`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Slot {
    /// `Trace::runs[i]`.
    Ran(usize),
    /// `Trace::skipped[i]`.
    Skipped(usize),
}

/// One controller of the plan, in plan order.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct Entry {
    /// The controller as the plan asked for it.
    pub spec: ControllerSpec,
    /// Wall time of the controller: its set-up, priming and closed loop.
    pub wall_time: Duration,
    /// Where its outcome is.
    pub slot: Slot,
}

/// The runs of [`Experiment::run`](crate::Experiment::run).
#[derive(Debug, Clone)]
#[non_exhaustive]
pub struct Trace {
    /// The scenario that was run (with any overrides applied).
    pub scenario: Scenario,
    /// One run per controller that ran, in the order asked.
    pub runs: Vec<Run>,
    /// Controllers that were not run.
    pub skipped: Vec<Skipped>,
    /// Modes removed offline because one of their sets is empty.
    pub exclusions: Vec<Exclusion>,
    /// Controllers that ran although their first step was infeasible
    /// ([`InfeasibleStart::Allow`](crate::plan::InfeasibleStart::Allow));
    /// Theorem 2 does not apply to them.
    pub infeasible_start: Vec<ControllerId>,
    /// What [`Parallelism::Auto`](anytime::Parallelism::Auto) measured and
    /// chose for every controller of the run (`None`: the plan named a
    /// parallelism).
    pub calibration: Option<Calibration>,
    /// Every controller of the plan, in plan order.
    pub entries: Vec<Entry>,
}

impl Trace {
    /// An empty trace of `scenario` with the offline `exclusions`, to which
    /// [`Trace::push`] adds.
    pub fn new(scenario: Scenario, exclusions: Vec<Exclusion>) -> Self {
        Trace {
            scenario,
            runs: Vec::new(),
            skipped: Vec::new(),
            exclusions,
            infeasible_start: Vec::new(),
            calibration: None,
            entries: Vec::new(),
        }
    }

    /// The run of a controller (the first, if the plan named it twice).
    pub fn run(&self, id: ControllerId) -> Option<&Run> {
        self.runs.iter().find(|r| r.controller == id)
    }

    /// Adds the outcome of `spec`, which took `wall_time`.
    pub fn push(&mut self, spec: ControllerSpec, o: Outcome, wall_time: Duration) {
        let slot = match o {
            Outcome::Ran { run, infeasible_start } => {
                if infeasible_start {
                    self.infeasible_start.push(run.controller);
                }
                self.runs.push(run);
                Slot::Ran(self.runs.len() - 1)
            }
            Outcome::Skipped(s) => {
                self.skipped.push(s);
                Slot::Skipped(self.skipped.len() - 1)
            }
        };
        self.entries.push(Entry { spec, wall_time, slot });
    }
}
