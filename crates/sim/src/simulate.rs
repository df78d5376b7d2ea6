//! Closed-loop experiments of a scenario: Algorithm 1 and the fixed-mode
//! baselines.
//!
//! This module owns [`simulate`], which builds the controllers of a
//! [`Scenario`] (offline data per mode: gains, tightening, terminal sets),
//! runs Algorithm 1 and every fixed-mode baseline that is feasible at step 0
//! on the same random stream, and returns a [`Trace`].

use std::sync::Arc;

use anytime::{Controller, Decision, Exclusion, Mode, Options, Parallelism};
use faer::ColRef;
use mpc::{Progress, TerminalStore};

use crate::closed_loop::{
    Choice, ControllerId, LoopSetup, Policy, PolicyStep, Run, run_closed_loop,
};
use crate::error::Error;
use crate::estimator::{Disturbance, Estimator};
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
    /// Modes removed offline because one of their sets is empty.
    pub exclusions: Vec<Exclusion>,
}

impl Trace {
    /// The run of a controller.
    pub fn run(&self, id: ControllerId) -> Option<&Run> {
        self.runs.iter().find(|r| r.controller == id)
    }
}

/// A progress callback for the offline work: `(mode index, progress)`,
/// possibly called from several threads.
pub type ProgressFn = Arc<dyn Fn(usize, &Progress) + Send + Sync>;

/// Options of [`simulate`].
#[derive(Clone, Default)]
pub struct SimOptions {
    /// How each step solves its per-mode problems.
    pub parallelism: Parallelism,
    /// Also run every fixed-mode baseline.
    pub baselines: bool,
    /// Terminal-set cache shared by all controllers.
    pub store: Option<Arc<dyn TerminalStore>>,
    /// Progress of the offline work.
    pub on_progress: Option<ProgressFn>,
}

impl std::fmt::Debug for SimOptions {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SimOptions")
            .field("parallelism", &self.parallelism)
            .field("baselines", &self.baselines)
            .field("store", &self.store.is_some())
            .finish_non_exhaustive()
    }
}

impl Policy for Controller {
    fn step(&mut self, x_hat: ColRef<'_, f64>) -> PolicyStep {
        let st = Controller::step(self, x_hat);
        let mut mode_costs = vec![None; self.modes().len()];
        for o in &st.modes {
            if o.total.is_finite() {
                mode_costs[o.mode] = Some(o.total);
            }
        }
        let choice = match st.decision {
            Decision::Apply { mode, input } => Some(Choice { mode, input }),
            Decision::NoneFeasible => None,
        };
        PolicyStep { choice, mode_costs }
    }
}

/// The fixed-mode controller's mode index as seen by the loop (its table
/// has one entry, index 0, which is mode `i` of the scenario).
struct Fixed {
    inner: Controller,
    mode: usize,
    n_modes: usize,
}

impl Policy for Fixed {
    fn step(&mut self, x_hat: ColRef<'_, f64>) -> PolicyStep {
        let st = Policy::step(&mut self.inner, x_hat);
        let mut mode_costs = vec![None; self.n_modes];
        mode_costs[self.mode] = st.mode_costs.first().copied().flatten();
        PolicyStep {
            choice: st.choice.map(|c| Choice { mode: self.mode, input: c.input }),
            mode_costs,
        }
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
    })
}

/// Runs Algorithm 1 on `s` and, with `opts.baselines`, every fixed-mode
/// baseline, all on the same random stream (seed `s.seed`).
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
/// [`Error::Anytime`] with [`anytime::Error::AllModesExcluded`] when no
/// mode remains (the exclusions say which set is empty for each), other
/// offline failures, or invalid scenario data.
pub fn simulate(s: &Scenario, opts: &SimOptions) -> Result<Trace, Error> {
    s.validate()?;
    let cfg = s.rmpc_config()?;
    let modes = mode_table(s);
    let u_prev = to_col(&s.u_prev);
    let copts =
        Options { parallelism: opts.parallelism, store: opts.store.clone(), ..Options::default() };
    let noop = |_: usize, _: &Progress| {};
    let progress: &(dyn Fn(usize, &Progress) + Sync) = match &opts.on_progress {
        Some(f) => &**f,
        None => &noop,
    };
    let mut ctrl = Controller::with_progress(
        &cfg,
        &modes,
        s.alpha,
        s.initial_mode_index(),
        u_prev.as_ref(),
        &copts,
        progress,
    )?;
    let exclusions = ctrl.excluded().to_vec();
    let setup = loop_setup(s)?;
    let n = s.n();
    let fresh = || -> Result<(Estimator, Disturbance), Error> {
        Ok((Estimator::from_scenario(s)?, Disturbance::new(&s.disturbance, n, s.seed)))
    };
    let (e, d) = fresh()?;
    let mut runs = vec![run_closed_loop(&setup, ControllerId::Anytime, &mut ctrl, e, d)];
    let mut skipped = Vec::new();
    if opts.baselines {
        for (i, m) in modes.iter().enumerate() {
            let id = ControllerId::FixedMode(i);
            if exclusions.iter().any(|x| x.mode == i) {
                skipped.push(Skipped { controller: id, reason: SkipReason::Excluded });
                continue;
            }
            let inner = Controller::with_progress(
                &cfg,
                &[*m],
                0.0,
                0,
                u_prev.as_ref(),
                &copts,
                &|_, p| progress(i, p),
            )?;
            let mut fixed = Fixed { inner, mode: i, n_modes: modes.len() };
            let mut fs = setup.clone();
            fs.initial_mode = i;
            let (e, d) = fresh()?;
            let run = run_closed_loop(&fs, id, &mut fixed, e, d);
            if run.records.first().is_some_and(|r| !r.feasible) {
                skipped.push(Skipped { controller: id, reason: SkipReason::InfeasibleAtStart });
            } else {
                runs.push(run);
            }
        }
    }
    Ok(Trace { scenario: s.clone(), runs, skipped, exclusions })
}
