//! What to run and how to build: [`RunPlan`] and [`OfflineOptions`].
//!
//! This module owns the values every front hands to an
//! [`Experiment`](crate::Experiment): a [`RunPlan`] for
//! [`Experiment::run`](crate::Experiment::run), the one run path (the
//! controllers as [`ControllerSpec`]s, the parallelism of their steps, the
//! [`InfeasibleStart`] policy and the [`SolverLimits`] of every solve), and
//! [`OfflineOptions`] for the offline build (the terminal-set cache and the
//! progress callback). It depends on `anytime` and
//! [`closed_loop::ControllerId`](crate::closed_loop::ControllerId) alone.

use anytime::{Parallelism, SelectionRule, SolverLimits};

use crate::closed_loop::ControllerId;

/// A controller to run in closed loop.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct ControllerSpec {
    /// Algorithm 1 ([`ControllerId::Anytime`]) or a fixed mode.
    pub id: ControllerId,
    /// The selection rule of Algorithm 1 (ignored by a fixed mode).
    pub selection: SelectionRule,
}

impl ControllerSpec {
    /// Algorithm 1 with the paper's rule.
    pub fn anytime() -> Self {
        ControllerSpec { id: ControllerId::Anytime, selection: SelectionRule::default() }
    }
    /// The fixed-mode robust MPC of mode `i` (0-based).
    pub fn fixed_mode(i: usize) -> Self {
        ControllerSpec { id: ControllerId::FixedMode(i), ..ControllerSpec::anytime() }
    }
    /// With a selection rule.
    #[must_use]
    pub fn with_selection(mut self, rule: SelectionRule) -> Self {
        self.selection = rule;
        self
    }
}

/// What a run does with a controller whose first step
/// [`is_infeasible`](crate::closed_loop::is_infeasible)
/// (no mode's problem is feasible at $\hat x_0$: Theorem 2 does not apply).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum InfeasibleStart {
    /// Algorithm 1's infeasible start is
    /// [`Error::InfeasibleStart`](crate::Error::InfeasibleStart) and ends
    /// the run (no later controller runs); a fixed mode's stops at step 0
    /// and is listed in
    /// [`Trace::skipped`](crate::Trace::skipped). What `rmpc simulate`
    /// does by default.
    #[default]
    Fail,
    /// Every such controller stops at step 0 and is listed in
    /// [`Trace::skipped`](crate::Trace::skipped), Algorithm 1 included, and
    /// the run goes on (campaigns: the row says `infeasible-at-start`).
    Skip,
    /// Every controller runs on from its infeasible first step and is
    /// listed in [`Trace::infeasible_start`](crate::Trace::infeasible_start)
    /// (`--allow-infeasible-start`).
    Allow,
}

/// What [`Experiment::run`](crate::Experiment::run) runs: the controllers,
/// in order, all on the same random streams and the same tables, with one
/// parallelism, one infeasible-start policy and one set of solver limits.
///
/// `#[non_exhaustive]`: start from [`RunPlan::new`] (or
/// [`RunPlan::anytime_and_baselines`]) and use the `with_*` methods.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct RunPlan {
    /// The controllers, run in this order.
    pub controllers: Vec<ControllerSpec>,
    /// How every step solves its per-mode problems (default: sequential).
    /// [`Parallelism::Auto`] is measured once, by the run, for all its
    /// controllers ([`Trace::calibration`](crate::Trace::calibration) says
    /// what it chose).
    pub parallelism: Parallelism,
    /// What to do with a controller whose first step is infeasible.
    pub infeasible_start: InfeasibleStart,
    /// The iteration cap and time budget of every QP solve (default: none).
    pub limits: SolverLimits,
}

impl Default for RunPlan {
    fn default() -> Self {
        RunPlan::new(Vec::new())
    }
}

impl RunPlan {
    /// A plan of `controllers`, sequential solves, [`InfeasibleStart::Fail`],
    /// no solver limits.
    pub fn new(controllers: Vec<ControllerSpec>) -> Self {
        RunPlan {
            controllers,
            parallelism: Parallelism::Sequential,
            infeasible_start: InfeasibleStart::default(),
            limits: SolverLimits::NONE,
        }
    }
    /// Algorithm 1 (the paper's rule) and, with `baselines`, the fixed mode
    /// of each of the `modes` modes: the controllers of `rmpc simulate`.
    pub fn anytime_and_baselines(modes: usize, baselines: bool) -> Self {
        let fixed = if baselines { modes } else { 0 };
        RunPlan::new(
            std::iter::once(ControllerSpec::anytime())
                .chain((0..fixed).map(ControllerSpec::fixed_mode))
                .collect(),
        )
    }
    /// With a parallelism of the per-mode solves.
    #[must_use]
    pub fn with_parallelism(mut self, p: Parallelism) -> Self {
        self.parallelism = p;
        self
    }
    /// With an infeasible-start policy.
    #[must_use]
    pub fn with_infeasible_start(mut self, policy: InfeasibleStart) -> Self {
        self.infeasible_start = policy;
        self
    }
    /// With solver limits (validated by [`SolverLimits::new`]).
    #[must_use]
    pub fn with_limits(mut self, limits: SolverLimits) -> Self {
        self.limits = limits;
        self
    }
}

/// Options of the offline build: the terminal-set cache and the progress
/// callback of [`Experiment::build_tables`](crate::Experiment::build_tables).
/// They are `anytime`'s [`TablesOptions`](anytime::TablesOptions), which
/// the build hands on: one definition, under the name the fronts of `sim`
/// use. Start from [`OfflineOptions::default`] and use the `with_*`
/// methods.
pub type OfflineOptions = anytime::TablesOptions;
