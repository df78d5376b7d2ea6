//! One prepared experiment for every front: scenario → prepare → tables →
//! run → outputs.
//!
//! This module owns [`Experiment`], what [`Scenario::prepare`] returns: a
//! scenario validated once, with its typed parts (the robust MPC problem
//! [`mpc::RmpcConfig`], the mode table, the true plant of eq. (2)
//! discretized once per mode, $\mathcal S$ and $\mathcal U$, the estimator
//! and the disturbance with any replay rows read once, and the
//! [`LoopSetup`]). [`Experiment::build_tables`] is the one build path of the
//! offline [`Tables`]; [`Experiment::run`] is the one run path: it runs the
//! controllers of a [`RunPlan`] ([`ControllerSpec`]: Algorithm 1 with a
//! selection rule, or a fixed mode) in closed loop on those tables, with
//! [`Parallelism::Auto`] resolved once for all of them, the plan's solver
//! limits, and one infeasible-start rule
//! ([`is_infeasible`](crate::closed_loop::is_infeasible)) under
//! the plan's [`InfeasibleStart`] policy: a fault at step 0 (an estimate
//! fault or a capped solve) is not an infeasible start. `rmpc simulate`,
//! `rmpc qp`, `rmpc sets`, campaigns, `cargo xtask fixtures`, the benches
//! and the Python package all go through it.
//!
//! The timed region of a step (`step_time_us`) is the controller's step
//! alone, into reused buffers: the loop allocates nothing inside it (the
//! `alloc` test of `tests` counts it for every controller kind).

mod output_rows;
mod plant_model;
mod prepare;
mod setpoint;

pub use prepare::{MAGNITUDE_LIMIT, PRODUCT_LIMIT};

use std::sync::Arc;

use anytime::{
    Calibration, Controller, ControllerOptions, Mode, Parallelism, ProgressFn, SolverLimits,
    Tables, TablesOptions,
};
use faer::ColRef;
use mpc::{RmpcConfig, TerminalStore};

use crate::closed_loop::{ControllerId, LoopSetup, Stopwatch, WallClock, run_closed_loop_with};
use crate::error::Error;
use crate::estimator::{Disturbance, Estimator};
use crate::faults::FaultDraws;
use crate::plan::{ControllerSpec, InfeasibleStart, RunPlan};
use crate::plant::Plant;
use crate::scenario::{Scenario, ScenarioError};
use crate::trace::{Outcome, SkipReason, Skipped, Trace};

/// A scenario validated once, with the typed parts of its runs (see the
/// module docs). Cheap to clone (the replay rows and the problem are
/// shared).
#[derive(Debug, Clone)]
pub struct Experiment {
    scenario: Scenario,
    config: Arc<RmpcConfig>,
    modes: Vec<Mode>,
    setup: LoopSetup,
    estimator: Estimator,
    disturbance: Disturbance,
    /// The set-point $(x_s, u_s)$ of `[setpoint]`, if any: the problem of
    /// `config` is in the deviations from it.
    operating: Option<anytime::OperatingPoint>,
}

impl Experiment {
    /// The scenario (validated; with any overrides applied).
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }
    /// The set-point $(x_s, u_s)$ of `[setpoint]`, if any.
    pub fn operating_point(&self) -> Option<&anytime::OperatingPoint> {
        self.operating.as_ref()
    }
    /// The robust MPC problem apart from the modes (in the deviations from
    /// the set-point, if there is one: $\mathcal Z = (\mathcal S - x_s)
    /// \times (\mathcal U - u_s)$).
    pub fn config(&self) -> &RmpcConfig {
        &self.config
    }
    /// The mode table $\Delta$.
    pub fn modes(&self) -> &[Mode] {
        &self.modes
    }
    /// The fixed data of a run (plant, sets, weights, initial condition, faults).
    pub fn setup(&self) -> &LoopSetup {
        &self.setup
    }
    /// The true plant of eq. (2), discretized for every mode's delay.
    pub fn plant(&self) -> &Plant {
        &self.setup.plant
    }
    /// The estimator of a run, at the start of its stream.
    pub fn estimator(&self) -> Estimator {
        self.estimator.clone()
    }
    /// The process-noise sampler of a run, at the start of its stream.
    pub fn disturbance(&self) -> Disturbance {
        self.disturbance.clone()
    }
    /// The same experiment with another seed (estimation errors,
    /// disturbances and faults drawn afresh; nothing to validate).
    #[must_use]
    pub fn with_seed(mut self, seed: u64) -> Self {
        self.scenario.seed = seed;
        self.estimator = self.estimator.with_seed(seed);
        self.disturbance = self.disturbance.with_seed(seed);
        self.setup.faults = FaultDraws::new(&self.scenario.faults, seed);
        self
    }

    /// The same experiment from another initial state, which must be
    /// finite and lie in $\mathcal S$.
    ///
    /// # Errors
    /// [`ScenarioError::Invalid`] on `x0`.
    pub fn with_x0(mut self, x0: &[f64]) -> Result<Self, ScenarioError> {
        prepare::check_x0(&self.setup.state_set, x0, &self.scenario.plant.names())?;
        self.scenario.x0 = x0.to_vec();
        self.setup.x0 = crate::scenario::to_col(x0);
        Ok(self)
    }

    /// The same experiment from another previous input $u_{-1}$, which must
    /// have $m$ finite entries and lie in $\mathcal U$ (the rate limits of
    /// the first step are taken from it).
    ///
    /// # Errors
    /// [`ScenarioError::Invalid`] on `u_prev`.
    pub fn with_u_prev(mut self, u_prev: &[f64]) -> Result<Self, ScenarioError> {
        prepare::check_u_prev(&self.setup.input_set, u_prev, &self.scenario.plant.names())?;
        self.scenario.u_prev = u_prev.to_vec();
        self.setup.u_prev = crate::scenario::to_col(u_prev);
        Ok(self)
    }

    /// Builds the offline tables (the one build path of the offline data).
    ///
    /// # Errors
    /// [`Error::Anytime`] with [`anytime::Error::AllModesExcluded`] when no
    /// mode remains (the exclusions say which set is empty for each), other
    /// offline failures; with a set-point, [`ScenarioError::Invalid`] at
    /// `setpoint.x` when a mode's sets are empty around it (every mode's:
    /// the first is named) or its first problem at the set-point itself is
    /// infeasible (the set-point is not admissible for that mode).
    pub fn build_tables(
        &self,
        store: Option<Arc<dyn TerminalStore>>,
        on_progress: Option<Arc<ProgressFn>>,
    ) -> Result<Tables, Error> {
        let mut topts = TablesOptions::default();
        topts.store = store;
        topts.on_progress = on_progress;
        let built = Tables::build_at(&self.config, &self.modes, self.operating.clone(), &topts);
        let tables = match built {
            // With a set-point, no mode left means the set-point is the cause.
            Err(anytime::Error::AllModesExcluded { exclusions })
                if self.operating.is_some() && !exclusions.is_empty() =>
            {
                return Err(setpoint::inadmissible(&exclusions[0]).into());
            }
            other => other?,
        };
        setpoint::check_admissible(&self.scenario, &tables)?;
        Ok(tables)
    }

    /// The fingerprint of this experiment's offline problem (configuration
    /// and mode table, [`anytime::problem_fingerprint`]): the one a tables
    /// file must carry to be used for it. Closed-loop settings (seed, x0,
    /// steps, α, the estimator) do not enter it.
    ///
    /// # Errors
    /// [`Error::Artifact`] if the configuration cannot be serialized.
    pub fn fingerprint(&self) -> Result<String, Error> {
        Ok(anytime::problem_fingerprint_at(&self.config, &self.modes, self.operating.as_ref())?)
    }

    /// Reads the tables file `path` (written by `rmpc build` or
    /// [`crate::TablesFile::save`]) and checks that it holds this
    /// experiment's problem.
    ///
    /// # Errors
    /// [`Error::Artifact`] naming the file and what is wrong with it
    /// (truncated, corrupted, another version, another problem).
    pub fn load_tables(&self, path: impl AsRef<std::path::Path>) -> Result<Tables, Error> {
        use crate::TablesFile;
        Ok(Tables::load(path, Some(&self.fingerprint()?))?)
    }

    /// The options of the controllers: α, the initial mode and $u_{-1}$ of
    /// the scenario.
    pub fn controller_options(&self, parallelism: Parallelism) -> ControllerOptions {
        ControllerOptions::default()
            .with_alpha(self.setup.alpha)
            .with_initial_mode(self.setup.initial_mode)
            .with_u_prev(self.setup.u_prev.clone())
            .with_parallelism(parallelism)
    }

    /// Whether Algorithm 1's steps on `tables` run faster sequentially or on
    /// rayon's pool, measured on a nominal loop from $x_0$ in the initial mode
    /// ([`anytime::Controller::calibrate`], [`anytime::CALIBRATION_STEPS`]
    /// steps each way, with no solver limits): what [`Parallelism::Auto`]
    /// resolves to. [`Experiment::run`] measures it once per run (with the
    /// plan's limits) for every controller, instead of letting each
    /// controller calibrate at its own `prime`.
    ///
    /// # Errors
    /// A controller that cannot be set up.
    pub fn calibrate(&self, tables: &Arc<Tables>) -> Result<Calibration, Error> {
        self.calibrate_with(tables, SolverLimits::NONE)
    }

    fn calibrate_with(
        &self,
        tables: &Arc<Tables>,
        limits: SolverLimits,
    ) -> Result<Calibration, Error> {
        let mut ctrl = Controller::new(tables.clone(), self.controller_options(Parallelism::Auto))?;
        if !limits.is_none() {
            ctrl.set_solver_limits(limits);
        }
        Ok(ctrl.calibrate(self.setup.x0.as_ref(), anytime::CALIBRATION_STEPS)?)
    }

    /// Runs the controllers of `plan` in closed loop on `tables` (built by
    /// [`Experiment::build_tables`] of this experiment, or of one that
    /// differs only in closed-loop settings), each on the same random
    /// streams, in the plan's order, timed by the wall clock: the one run
    /// path of every front.
    ///
    /// [`Parallelism::Auto`] is measured once, here, and the choice used by
    /// every controller ([`Trace::calibration`]); the plan's solver limits
    /// apply to every solve.
    ///
    /// # Errors
    /// [`Error::InfeasibleStart`] when Algorithm 1's first step is
    /// infeasible under [`InfeasibleStart::Fail`] (no later controller is
    /// run then), with the closest mode's constraint that cannot be met; a
    /// controller that cannot be set up.
    pub fn run(&self, tables: &Arc<Tables>, plan: &RunPlan) -> Result<Trace, Error> {
        self.run_timed(tables, plan, &mut WallClock::default())
    }

    /// [`Experiment::run`] with the timed region of every step measured by
    /// `clock` (which sees exactly the regions `step_time_us` and
    /// `prepare_time_us` report, two per step, for every controller in
    /// turn).
    ///
    /// # Algorithm
    /// For each controller: Algorithm 1 (or one mode's robust MPC) through
    /// [`anytime::Controller`], primed at $x_0$; the true plant by eq. (2)
    /// with the delay of the mode in force. A fixed mode excluded offline is
    /// skipped; a first step that
    /// [`is_infeasible`](crate::closed_loop::is_infeasible) stops
    /// the run unless the plan allows it.
    ///
    /// # Errors
    /// As [`Experiment::run`].
    pub fn run_timed(
        &self,
        tables: &Arc<Tables>,
        plan: &RunPlan,
        clock: &mut dyn Stopwatch,
    ) -> Result<Trace, Error> {
        let mut trace = Trace::new(self.scenario.clone(), tables.excluded().to_vec());
        let parallelism = match plan.parallelism {
            Parallelism::Auto => {
                let c = self.calibrate_with(tables, plan.limits)?;
                trace.calibration = Some(c);
                c.choice
            }
            p => p,
        };
        for spec in &plan.controllers {
            let t0 = std::time::Instant::now();
            let outcome = self.run_controller(tables, spec, parallelism, plan, clock)?;
            let wall_time = t0.elapsed();
            if let Outcome::Skipped(s) = &outcome
                && s.controller == ControllerId::Anytime
                && s.reason == SkipReason::InfeasibleAtStart
                && plan.infeasible_start == InfeasibleStart::Fail
            {
                return Err(match &s.closest {
                    Some((mode, detail)) => Error::InfeasibleStart {
                        mode: *mode,
                        detail: detail.clone(),
                        names: Box::new(self.scenario.plant.names()),
                    },
                    None => Error::Anytime(anytime::Error::AllModesExcluded {
                        exclusions: tables.excluded().to_vec(),
                    }),
                });
            }
            trace.push(*spec, outcome, wall_time);
        }
        Ok(trace)
    }

    /// One controller of [`Experiment::run_timed`].
    fn run_controller(
        &self,
        tables: &Arc<Tables>,
        spec: &ControllerSpec,
        parallelism: Parallelism,
        plan: &RunPlan,
        clock: &mut dyn Stopwatch,
    ) -> Result<Outcome, Error> {
        let copts = self.controller_options(parallelism).with_selection(spec.selection);
        let (mut ctrl, only) = match spec.id {
            ControllerId::Anytime => (Controller::new(tables.clone(), copts)?, None),
            ControllerId::FixedMode(i) => {
                if tables.exclusion(i).is_some() {
                    return Ok(Outcome::Skipped(Skipped {
                        controller: spec.id,
                        reason: SkipReason::Excluded,
                        closest: None,
                    }));
                }
                (Controller::fixed_mode(tables.clone(), i, copts)?, Some(i))
            }
        };
        if !plan.limits.is_none() {
            ctrl.set_solver_limits(plan.limits);
        }
        let mut setup = self.setup.clone();
        setup.initial_mode = ctrl.initial_mode();
        // Offline preparation: warm-start every problem near x0, so that
        // step 0 is not a cold solve.
        ctrl.prime(setup.x0.as_ref())?;
        let stop = plan.infeasible_start != InfeasibleStart::Allow;
        let (run, infeasible) = run_closed_loop_with(
            &setup,
            spec.id,
            &mut ctrl,
            self.estimator(),
            self.disturbance(),
            clock,
            stop,
        );
        if infeasible && stop {
            let x_hat = crate::scenario::to_col(&run.records[0].x_hat);
            let closest = closest_mode(tables, &setup, setup.initial_mode, x_hat.as_ref(), only)
                .ok()
                .flatten();
            return Ok(Outcome::Skipped(Skipped {
                controller: spec.id,
                reason: SkipReason::InfeasibleAtStart,
                closest,
            }));
        }
        Ok(Outcome::Ran { run, infeasible_start: infeasible })
    }
}

/// Among the candidate modes of current mode `current` (only `only` if
/// given), the one whose problem at `x_hat` is closest to feasible, with
/// its constraint that cannot be met (`None` if every problem is feasible
/// or none exists).
fn closest_mode(
    tables: &Tables,
    setup: &LoopSetup,
    current: usize,
    x_hat: ColRef<'_, f64>,
    only: Option<usize>,
) -> Result<Option<(usize, mpc::Infeasibility)>, Error> {
    let eps_k = setup.eps[current];
    // The tables' coordinates: deviations from the set-point, if any.
    let (x_hat, u_prev) = match tables.operating_point() {
        Some(op) => (x_hat - op.x(), &setup.u_prev - op.u()),
        None => (x_hat.to_owned(), setup.u_prev.clone()),
    };
    let mut best: Option<(usize, mpc::Infeasibility)> = None;
    for mode in 0..tables.modes().len() {
        if only.is_some_and(|m| m != mode) {
            continue;
        }
        let Some(qp) = tables.qp(current, mode) else { continue };
        let d = qp.infeasibility(x_hat.as_ref(), u_prev.as_ref(), eps_k)?;
        if let Some(d) = d
            && best.as_ref().is_none_or(|(_, b)| d.violation < b.violation)
        {
            best = Some((mode, d));
        }
    }
    Ok(best)
}

#[cfg(test)]
mod tests;
