//! What one step of Algorithm 1 returns.

use faer::Col;
use mpc::QpStatus;
use std::time::Duration;

/// The outcome of one mode's problem $\mathbb P_{\delta,\varepsilon}$ at a step.
#[derive(Debug, Clone, PartialEq)]
pub struct ModeOutcome {
    /// Index of the mode in the table.
    pub mode: usize,
    /// How the solve ended.
    pub status: QpStatus,
    /// $J^\star_{\delta,\varepsilon}$ (eq. 9a); `+∞` unless solved.
    pub cost: f64,
    /// $J^\star + \alpha\,\pi(\delta)$ (Algorithm 1, line 7).
    pub total: f64,
    /// Wall time of this mode's solve (QP only).
    pub elapsed: Duration,
    /// QP solver iterations.
    pub iterations: u32,
}

/// The controller's decision at a step.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Decision {
    /// Apply `input` at the actuation instant and run the estimator in
    /// `mode` at the next step (Algorithm 1, lines 9–11).
    Apply {
        /// The chosen mode $(\delta^\star, \varepsilon^\star)$.
        mode: usize,
        /// $u_k = u^\star_{k|k}$.
        input: Col<f64>,
    },
    /// No mode's problem is feasible; [`Step::modes`] says why for each. By
    /// Theorem 2 this cannot happen after a feasible step unless the
    /// assumptions (error and disturbance bounds) were violated.
    NoneFeasible,
}

impl Decision {
    /// The input to apply, $u_k$, if the step decided one.
    ///
    /// ```
    /// use anytime::Decision;
    /// let d = Decision::Apply { mode: 1, input: faer::col![0.5, -1.0] };
    /// assert_eq!(d.input().map(|u| u[1]), Some(-1.0));
    /// assert_eq!(Decision::NoneFeasible.input(), None);
    /// ```
    pub fn input(&self) -> Option<&Col<f64>> {
        match self {
            Decision::Apply { input, .. } => Some(input),
            Decision::NoneFeasible => None,
        }
    }

    /// The mode chosen for the next step, if the step decided one.
    pub fn mode(&self) -> Option<usize> {
        match self {
            Decision::Apply { mode, .. } => Some(*mode),
            Decision::NoneFeasible => None,
        }
    }
}

/// Everything one step of Algorithm 1 produced.
#[derive(Debug, Clone, PartialEq)]
pub struct Step {
    /// What to apply.
    pub decision: Decision,
    /// The mode $(\delta_k, \varepsilon_k)$ that produced this step's estimate.
    pub current_mode: usize,
    /// One entry per mode that was solved (excluded modes are absent), in
    /// table order.
    pub modes: Vec<ModeOutcome>,
    /// Wall time of the whole step (forming and solving all problems).
    pub elapsed: Duration,
    /// Whether the input is the shifted previous plan of eq. (15), applied
    /// because no mode's solve finished with a verdict (iteration cap, time
    /// budget or numerical failure) or because the step had no usable
    /// estimate ([`Step::estimate_fault`]).
    pub fallback: bool,
    /// Why the step had no usable estimate, when it had none (no mode was
    /// solved then: [`Step::modes`] is empty).
    pub estimate_fault: Option<EstimateFault>,
}

/// Why the controller could not use the estimate of a step, as it detects
/// it (see [`crate::Controller::step_missing_into`] and
/// [`crate::Controller::step_timed_into`]).
///
/// An estimate that is finite and on time but wrong (an error beyond
/// $\varepsilon$) cannot be detected by the controller: that violates the
/// assumption of Theorem 2 and is only visible in the margins.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum EstimateFault {
    /// The estimator returned nothing.
    Missing,
    /// The estimate arrived after the delay $\delta_k$ of the mode in
    /// force, too late to compute $u_k$ for its actuation instant.
    Late,
    /// The estimate has a NaN or infinite entry.
    NonFinite,
}

impl std::fmt::Display for EstimateFault {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            EstimateFault::Missing => "missing",
            EstimateFault::Late => "late",
            EstimateFault::NonFinite => "non-finite",
        })
    }
}

impl Step {
    /// An empty step record, to be filled by [`crate::Controller::step_into`].
    pub fn empty() -> Self {
        Step {
            decision: Decision::NoneFeasible,
            current_mode: 0,
            modes: Vec::new(),
            elapsed: Duration::ZERO,
            fallback: false,
            estimate_fault: None,
        }
    }
}
