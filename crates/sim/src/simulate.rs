//! Closed-loop experiments of a scenario: Algorithm 1 and the fixed-mode
//! baselines.
//!
//! This module owns [`simulate`], which builds the offline [`Tables`] of a
//! [`Scenario`] once (per mode: gains, tightening, terminal set; per mode
//! pair: the condensed QP), runs Algorithm 1 and every fixed-mode baseline
//! that is feasible at step 0 on those shared tables and on the same random
//! stream, and returns a [`Trace`]. [`build_tables`] is the one build path
//! of the offline data for every command (`rmpc simulate`, `sets`, `qp`)
//! and for `cargo xtask fixtures`.

use std::sync::Arc;

use anytime::{
    Controller, ControllerOptions, Decision, Exclusion, Mode, Parallelism, ProgressFn, Step,
    Tables, TablesOptions,
};
use faer::ColRef;
use mpc::TerminalStore;

use crate::closed_loop::{
    Choice, ControllerId, LoopSetup, Policy, PolicyStep, Run, run_closed_loop,
};
use crate::error::Error;
use crate::estimator::{Disturbance, Estimator};
use crate::faults::FaultDraws;
use crate::plant::Plant;
use crate::scenario::{Scenario, to_col, to_mat};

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
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Skipped {
    /// The controller.
    pub controller: ControllerId,
    /// Why.
    pub reason: SkipReason,
    /// For [`SkipReason::InfeasibleAtStart`]: the constraint that cannot be
    /// met at the first estimate (`None` if the diagnosis failed).
    pub detail: Option<mpc::Infeasibility>,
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
    /// Modes removed offline because one of their sets is empty.
    pub exclusions: Vec<Exclusion>,
    /// Controllers that ran although their first step was infeasible
    /// ([`SimOptions::allow_infeasible_start`]); Theorem 2 does not apply
    /// to them.
    pub infeasible_start: Vec<ControllerId>,
}

impl Trace {
    /// The run of a controller.
    pub fn run(&self, id: ControllerId) -> Option<&Run> {
        self.runs.iter().find(|r| r.controller == id)
    }
}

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

fn policy_step(st: Step, modes: usize) -> PolicyStep {
    let mut mode_costs = vec![None; modes];
    for o in &st.modes {
        if o.total.is_finite() {
            mode_costs[o.mode] = Some(o.total);
        }
    }
    let choice = match st.decision {
        Decision::Apply { mode, input } => Some(Choice { mode, input }),
        Decision::NoneFeasible => None,
    };
    PolicyStep { choice, mode_costs, fallback: st.fallback, estimate_fault: st.estimate_fault }
}

impl Policy for Controller {
    fn step(&mut self, x_hat: ColRef<'_, f64>) -> PolicyStep {
        let st = Controller::step(self, x_hat);
        policy_step(st, self.modes().len())
    }
    fn step_timed(&mut self, x_hat: ColRef<'_, f64>, latency: f64) -> PolicyStep {
        let mut st = Step::empty();
        self.step_timed_into(x_hat, latency, &mut st);
        policy_step(st, self.modes().len())
    }
    fn step_missing(&mut self) -> PolicyStep {
        let mut st = Step::empty();
        self.step_missing_into(&mut st);
        policy_step(st, self.modes().len())
    }
    fn cap_next_step(&mut self) {
        Controller::cap_next_step(self);
    }
}

/// The mode table of a scenario.
pub fn mode_table(s: &Scenario) -> Vec<Mode> {
    s.modes.iter().map(|m| Mode::new(m.delay, m.eps, m.penalty)).collect()
}

/// The fixed data of a run of `s`.
///
/// # Errors
/// [`Error`] if the scenario's sets or plant are rejected.
pub fn loop_setup(s: &Scenario) -> Result<LoopSetup, Error> {
    Ok(LoopSetup {
        plant: Plant::from_scenario(s)?,
        state_set: s.state_set()?,
        input_set: s.input_set()?,
        q: to_mat(&s.cost.q),
        r: to_mat(&s.cost.r),
        eps: s.modes.iter().map(|m| m.eps).collect(),
        penalty: s.modes.iter().map(|m| m.penalty).collect(),
        alpha: s.alpha,
        x0: to_col(&s.x0),
        u_prev: to_col(&s.u_prev),
        initial_mode: s.initial_mode_index(),
        steps: s.steps,
        delays: s.modes.iter().map(|m| m.delay).collect(),
        faults: FaultDraws::new(&s.faults, s.seed),
    })
}

/// Builds the offline tables of `s` (the one build path of the offline
/// data), with the Gram matrices of the dual solver precomputed
/// ([`mpc::GramPolicy::Precomputed`]) so that no online step computes one,
/// when they fit in [`crate::scenario::GRAM_PRECOMPUTE_LIMIT_BYTES`]
/// ([`Scenario::gram_policy`]).
///
/// # Errors
/// [`Error::Anytime`] with [`anytime::Error::AllModesExcluded`] when no
/// mode remains (the exclusions say which set is empty for each), other
/// offline failures, or invalid scenario data.
pub fn build_tables(
    s: &Scenario,
    store: Option<Arc<dyn TerminalStore>>,
    on_progress: Option<Arc<ProgressFn>>,
) -> Result<Tables, Error> {
    s.validate()?;
    let cfg = s.rmpc_config()?;
    let mut topts = TablesOptions::default();
    topts.store = store;
    topts.on_progress = on_progress;
    // The full Gram matrices are computed offline when they fit, so that no
    // step fills one online (a bounded step from the first one; see the
    // `online` bench).
    topts.gram = s.gram_policy();
    Ok(Tables::build(&cfg, &mode_table(s), &topts)?)
}

/// The options of the controllers of `s`: its α, initial mode and $u_{-1}$.
pub fn controller_options(s: &Scenario, parallelism: Parallelism) -> ControllerOptions {
    ControllerOptions::default()
        .with_alpha(s.alpha)
        .with_initial_mode(s.initial_mode_index())
        .with_u_prev(to_col(&s.u_prev))
        .with_parallelism(parallelism)
}

/// Runs Algorithm 1 on `s` and, with `opts.baselines`, every fixed-mode
/// baseline, all on the same random stream (seed `s.seed`) and on one
/// shared build of the offline tables.
///
/// A fixed-mode baseline runs the robust MPC of one mode from step 0
/// (estimator in that mode throughout). It is skipped when the mode is
/// excluded offline, and dropped when its first step is infeasible
/// (Theorem 1 then gives no guarantee).
///
/// # Algorithm
/// Algorithm 1 through [`anytime::Controller`]; the true plant by eq. (2)
/// with the delay of the mode in force (see [`run_closed_loop`]).
///
/// # Errors
/// As [`build_tables`].
pub fn simulate(s: &Scenario, opts: &SimOptions) -> Result<Trace, Error> {
    let tables = Arc::new(build_tables(s, opts.store.clone(), opts.on_progress.clone())?);
    simulate_with(s, &tables, opts)
}

/// [`simulate`] on tables built already (by [`build_tables`] on the same
/// scenario, or on one that differs only in its closed-loop settings:
/// seed, steps, estimator, x0).
///
/// # Errors
/// Invalid scenario data, or a controller that cannot be set up.
pub fn simulate_with(
    s: &Scenario,
    tables: &Arc<Tables>,
    opts: &SimOptions,
) -> Result<Trace, Error> {
    let copts = controller_options(s, opts.parallelism);
    let mut ctrl = Controller::new(tables.clone(), copts.clone())?;
    let exclusions = tables.excluded().to_vec();
    let setup = loop_setup(s)?;
    let fresh = || -> Result<(Estimator, Disturbance), Error> {
        Ok((Estimator::from_scenario(s)?, Disturbance::from_scenario(s)?))
    };
    let (e, d) = fresh()?;
    // Offline preparation: warm-start every problem near x0, so that step 0
    // is not a cold solve.
    ctrl.prime(setup.x0.as_ref());
    let first = run_closed_loop(&setup, ControllerId::Anytime, &mut ctrl, e, d);
    let mut infeasible_start = Vec::new();
    if infeasible_first_step(&first) {
        if !opts.allow_infeasible_start {
            let x_hat = to_col(&first.records[0].x_hat);
            let (mode, detail) = closest_mode(tables, &setup, setup.initial_mode, &x_hat, None)?
                .ok_or_else(|| {
                    Error::Anytime(anytime::Error::AllModesExcluded {
                        exclusions: exclusions.clone(),
                    })
                })?;
            return Err(Error::InfeasibleStart { mode, detail });
        }
        infeasible_start.push(ControllerId::Anytime);
    }
    let mut runs = vec![first];
    let mut skipped = Vec::new();
    if opts.baselines {
        for i in 0..s.modes.len() {
            let id = ControllerId::FixedMode(i);
            if tables.exclusion(i).is_some() {
                skipped.push(Skipped {
                    controller: id,
                    reason: SkipReason::Excluded,
                    detail: None,
                });
                continue;
            }
            let mut fixed = Controller::fixed_mode(tables.clone(), i, copts.clone())?;
            fixed.prime(setup.x0.as_ref());
            let mut fs = setup.clone();
            fs.initial_mode = i;
            let (e, d) = fresh()?;
            let run = run_closed_loop(&fs, id, &mut fixed, e, d);
            if infeasible_first_step(&run) {
                if opts.allow_infeasible_start {
                    infeasible_start.push(id);
                    runs.push(run);
                } else {
                    let x_hat = to_col(&run.records[0].x_hat);
                    let detail = closest_mode(tables, &fs, i, &x_hat, Some(i))
                        .ok()
                        .flatten()
                        .map(|(_, d)| d);
                    skipped.push(Skipped {
                        controller: id,
                        reason: SkipReason::InfeasibleAtStart,
                        detail,
                    });
                }
            } else {
                runs.push(run);
            }
        }
    }
    Ok(Trace { scenario: s.clone(), runs, skipped, exclusions, infeasible_start })
}

/// Whether the first step of `run` found no feasible mode although it had
/// an estimate (a step without an estimate is a fault, not a start).
fn infeasible_first_step(run: &Run) -> bool {
    run.records.first().is_some_and(|r| !r.feasible && r.estimate_fault.is_none())
}

/// Among the candidate modes of current mode `current` (only `only` if
/// given), the one whose problem at `x_hat` is closest to feasible, with
/// its constraint that cannot be met (`None` if every problem is feasible
/// or none exists).
fn closest_mode(
    tables: &Tables,
    setup: &LoopSetup,
    current: usize,
    x_hat: &faer::Col<f64>,
    only: Option<usize>,
) -> Result<Option<(usize, mpc::Infeasibility)>, Error> {
    let eps_k = setup.eps[current];
    let mut best: Option<(usize, mpc::Infeasibility)> = None;
    for mode in 0..tables.modes().len() {
        if only.is_some_and(|m| m != mode) {
            continue;
        }
        let Some(qp) = tables.qp(current, mode) else { continue };
        let d = qp.infeasibility(x_hat.as_ref(), setup.u_prev.as_ref(), eps_k)?;
        if let Some(d) = d
            && best.is_none_or(|(_, b)| d.violation < b.violation)
        {
            best = Some((mode, d));
        }
    }
    Ok(best)
}
