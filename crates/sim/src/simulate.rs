//! Closed-loop experiments of a scenario in one call: Algorithm 1 and the
//! fixed-mode baselines, as `rmpc simulate` runs them.
//!
//! This module owns [`simulate`] and [`SimOptions`], a convenience over the
//! one run path: the scenario is prepared ([`Scenario::prepare`], validated
//! once), its offline [`Tables`] built once ([`Experiment::build_tables`](crate::Experiment::build_tables),
//! with the [`OfflineOptions`]), and the plan of [`SimOptions::plan`]
//! (Algorithm 1 first, then every fixed-mode baseline) runs on those shared
//! tables and the same random streams through [`Experiment::run`](crate::Experiment::run). When
//! Algorithm 1's first step is infeasible (and that is not allowed) the
//! simulation stops there with [`Error::InfeasibleStart`], before any
//! baseline runs; a baseline whose first step is infeasible stops at step 0
//! and is listed in [`Trace::skipped`].

use std::sync::Arc;

use anytime::{Parallelism, ProgressFn, SolverLimits, Tables};
use mpc::TerminalStore;

use crate::error::Error;
use crate::plan::{InfeasibleStart, OfflineOptions, RunPlan};
use crate::scenario::Scenario;
use crate::trace::Trace;

/// Options of [`simulate`]: what to run (the offline build has its own
/// [`OfflineOptions`]).
///
/// `#[non_exhaustive]`: start from [`SimOptions::default`] and set fields,
/// so that new fields do not break your code.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct SimOptions {
    /// How each step solves its per-mode problems (default: sequential;
    /// [`Parallelism::Auto`] is measured once per run).
    pub parallelism: Parallelism,
    /// Also run every fixed-mode baseline (default: yes).
    pub baselines: bool,
    /// Run a controller even when its first step is infeasible (default:
    /// no; Algorithm 1 then gives [`Error::InfeasibleStart`] and a baseline
    /// is listed in [`Trace::skipped`]). The controllers that ran so are
    /// listed in [`Trace::infeasible_start`].
    pub allow_infeasible_start: bool,
    /// The iteration cap and time budget of every QP solve (default: none).
    pub limits: SolverLimits,
}

impl Default for SimOptions {
    fn default() -> Self {
        SimOptions {
            parallelism: Parallelism::Sequential,
            baselines: true,
            allow_infeasible_start: false,
            limits: SolverLimits::NONE,
        }
    }
}

impl SimOptions {
    /// With or without the fixed-mode baselines.
    #[must_use]
    pub fn with_baselines(mut self, on: bool) -> Self {
        self.baselines = on;
        self
    }
    /// Whether to run controllers whose first step is infeasible.
    #[must_use]
    pub fn with_allow_infeasible_start(mut self, on: bool) -> Self {
        self.allow_infeasible_start = on;
        self
    }
    /// With a parallelism of the per-mode solves.
    #[must_use]
    pub fn with_parallelism(mut self, p: Parallelism) -> Self {
        self.parallelism = p;
        self
    }
    /// With solver limits.
    #[must_use]
    pub fn with_limits(mut self, limits: SolverLimits) -> Self {
        self.limits = limits;
        self
    }

    /// The run plan of these options for a table of `modes` modes:
    /// Algorithm 1 (the paper's rule) and, with `baselines`, every fixed
    /// mode; [`InfeasibleStart::Allow`] with `allow_infeasible_start`,
    /// [`InfeasibleStart::Fail`] otherwise.
    pub fn plan(&self, modes: usize) -> RunPlan {
        let policy = if self.allow_infeasible_start {
            InfeasibleStart::Allow
        } else {
            InfeasibleStart::Fail
        };
        RunPlan::anytime_and_baselines(modes, self.baselines)
            .with_parallelism(self.parallelism)
            .with_infeasible_start(policy)
            .with_limits(self.limits)
    }
}

/// Builds the offline tables of `s` (prepares it, then
/// [`Experiment::build_tables`](crate::Experiment::build_tables)).
///
/// # Errors
/// An invalid scenario, or as [`Experiment::build_tables`](crate::Experiment::build_tables).
pub fn build_tables(
    s: &Scenario,
    store: Option<Arc<dyn TerminalStore>>,
    on_progress: Option<Arc<ProgressFn>>,
) -> Result<Tables, Error> {
    s.prepare()?.build_tables(store, on_progress)
}

/// Runs Algorithm 1 on `s` and, with `opts.baselines`, every fixed-mode
/// baseline, all on the same random streams (seed `s.seed`) and on one
/// shared build of the offline tables (with `offline`).
///
/// # Errors
/// An invalid scenario, as [`Experiment::build_tables`](crate::Experiment::build_tables) and as
/// [`Experiment::run`](crate::Experiment::run) ([`Error::InfeasibleStart`]).
pub fn simulate(s: &Scenario, opts: &SimOptions, offline: &OfflineOptions) -> Result<Trace, Error> {
    let exp = s.prepare()?;
    let tables = Arc::new(exp.build_tables(offline.store.clone(), offline.on_progress.clone())?);
    exp.run(&tables, &opts.plan(exp.modes().len()))
}

/// [`simulate`] on tables built already (by [`build_tables`] on the same
/// scenario, or on one that differs only in its closed-loop settings:
/// seed, steps, estimator, x0).
///
/// # Errors
/// As [`Experiment::run`](crate::Experiment::run), and an invalid scenario.
pub fn simulate_with(
    s: &Scenario,
    tables: &Arc<Tables>,
    opts: &SimOptions,
) -> Result<Trace, Error> {
    let exp = s.prepare()?;
    exp.run(tables, &opts.plan(exp.modes().len()))
}
