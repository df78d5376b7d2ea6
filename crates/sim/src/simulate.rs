//! Closed-loop experiments of a scenario: Algorithm 1 and the fixed-mode
//! baselines, as `rmpc simulate` runs them.
//!
//! This module owns [`simulate`]: the scenario is prepared
//! ([`Scenario::prepare`], validated once), its offline [`Tables`] built once
//! ([`Experiment::build_tables`]), and Algorithm 1 and every fixed-mode
//! baseline run on those shared tables and the same random streams
//! ([`Experiment::run_one`]). Algorithm 1 runs first: when its first step is
//! infeasible (and that is not allowed) the simulation stops there with
//! [`Error::InfeasibleStart`], before any baseline runs; a baseline whose
//! first step is infeasible stops at step 0 and is listed in
//! [`Trace::skipped`].

use std::sync::Arc;

use anytime::{Parallelism, ProgressFn, Tables};
use mpc::TerminalStore;

use crate::closed_loop::ControllerId;
use crate::error::Error;
pub use crate::experiment::{ControllerSpec, Experiment, Outcome, SkipReason, Skipped, Trace};
use crate::scenario::Scenario;

/// Options of [`simulate`].
///
/// `#[non_exhaustive]`: start from [`SimOptions::default`] and set fields,
/// so that new fields do not break your code.
#[derive(Clone)]
#[non_exhaustive]
pub struct SimOptions {
    /// How each step solves its per-mode problems (default: sequential).
    pub parallelism: Parallelism,
    /// Also run every fixed-mode baseline (default: yes).
    pub baselines: bool,
    /// Terminal-set cache used to build the tables.
    pub store: Option<Arc<dyn TerminalStore>>,
    /// Progress of the offline work (returning `Break` cancels it).
    pub on_progress: Option<Arc<ProgressFn>>,
    /// Run a controller even when its first step is infeasible (default:
    /// no; Algorithm 1 then gives [`Error::InfeasibleStart`] and a baseline
    /// is listed in [`Trace::skipped`]). The controllers that ran so are
    /// listed in [`Trace::infeasible_start`].
    pub allow_infeasible_start: bool,
}

impl Default for SimOptions {
    fn default() -> Self {
        SimOptions {
            parallelism: Parallelism::Sequential,
            baselines: true,
            store: None,
            on_progress: None,
            allow_infeasible_start: false,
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
    /// With a terminal-set cache.
    #[must_use]
    pub fn with_store(mut self, store: Arc<dyn TerminalStore>) -> Self {
        self.store = Some(store);
        self
    }
    /// With a progress callback for the offline work.
    #[must_use]
    pub fn with_progress(mut self, f: Arc<ProgressFn>) -> Self {
        self.on_progress = Some(f);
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
}

impl std::fmt::Debug for SimOptions {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SimOptions")
            .field("parallelism", &self.parallelism)
            .field("baselines", &self.baselines)
            .field("store", &self.store.is_some())
            .field("allow_infeasible_start", &self.allow_infeasible_start)
            .finish_non_exhaustive()
    }
}

/// Builds the offline tables of `s` (prepares it, then
/// [`Experiment::build_tables`]).
///
/// # Errors
/// An invalid scenario, or as [`Experiment::build_tables`].
pub fn build_tables(
    s: &Scenario,
    store: Option<Arc<dyn TerminalStore>>,
    on_progress: Option<Arc<ProgressFn>>,
) -> Result<Tables, Error> {
    s.prepare()?.build_tables(store, on_progress)
}

/// Runs Algorithm 1 on `s` and, with `opts.baselines`, every fixed-mode
/// baseline, all on the same random streams (seed `s.seed`) and on one
/// shared build of the offline tables.
///
/// # Errors
/// An invalid scenario, as [`Experiment::build_tables`], and
/// [`Error::InfeasibleStart`] (see [`simulate_experiment`]).
pub fn simulate(s: &Scenario, opts: &SimOptions) -> Result<Trace, Error> {
    let exp = s.prepare()?;
    let tables = Arc::new(exp.build_tables(opts.store.clone(), opts.on_progress.clone())?);
    simulate_experiment(&exp, &tables, opts)
}

/// [`simulate`] on tables built already (by [`build_tables`] on the same
/// scenario, or on one that differs only in its closed-loop settings:
/// seed, steps, estimator, x0).
///
/// # Errors
/// As [`simulate_experiment`], and an invalid scenario.
pub fn simulate_with(
    s: &Scenario,
    tables: &Arc<Tables>,
    opts: &SimOptions,
) -> Result<Trace, Error> {
    simulate_experiment(&s.prepare()?, tables, opts)
}

/// The controllers of [`simulate`]: Algorithm 1 (the paper's rule) and,
/// with `opts.baselines`, every fixed mode.
pub fn controllers(exp: &Experiment, opts: &SimOptions) -> Vec<ControllerSpec> {
    let spec = |s: ControllerSpec| {
        s.with_parallelism(opts.parallelism)
            .with_allow_infeasible_start(opts.allow_infeasible_start)
    };
    let baselines = if opts.baselines { exp.modes().len() } else { 0 };
    std::iter::once(spec(ControllerSpec::anytime()))
        .chain((0..baselines).map(|i| spec(ControllerSpec::fixed_mode(i))))
        .collect()
}

/// Runs the controllers of [`simulate`] on a prepared experiment.
///
/// # Errors
/// [`Error::InfeasibleStart`] when Algorithm 1's first step is infeasible
/// and `opts.allow_infeasible_start` is off (no baseline is run then), with
/// the closest mode's constraint that cannot be met; a controller that
/// cannot be set up.
pub fn simulate_experiment(
    exp: &Experiment,
    tables: &Arc<Tables>,
    opts: &SimOptions,
) -> Result<Trace, Error> {
    let mut trace = Trace::new(exp, tables);
    // Parallelism::Auto is measured once, for every controller of the run.
    let mut opts = opts.clone();
    if opts.parallelism == Parallelism::Auto {
        opts.parallelism = exp.calibrate(tables)?.choice;
    }
    for spec in controllers(exp, &opts) {
        let outcome = exp.run_one(tables, &spec)?;
        if let Outcome::Skipped(s) = &outcome
            && s.controller == ControllerId::Anytime
            && s.reason == SkipReason::InfeasibleAtStart
        {
            return Err(match s.closest {
                Some((mode, detail)) => Error::InfeasibleStart { mode, detail },
                None => Error::Anytime(anytime::Error::AllModesExcluded {
                    exclusions: tables.excluded().to_vec(),
                }),
            });
        }
        trace.push(outcome);
    }
    Ok(trace)
}

/// The options of the controllers of `s` (its α, initial mode and
/// $u_{-1}$), as [`Experiment::controller_options`] of its experiment.
pub fn controller_options(s: &Scenario, parallelism: Parallelism) -> anytime::ControllerOptions {
    anytime::ControllerOptions::default()
        .with_alpha(s.alpha)
        .with_initial_mode(s.initial_mode_index())
        .with_u_prev(crate::scenario::to_col(&s.u_prev))
        .with_parallelism(parallelism)
}
