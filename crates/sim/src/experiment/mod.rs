//! One prepared experiment for every front: scenario → prepare → tables →
//! run → outputs.
//!
//! This module owns [`Experiment`], what [`Scenario::prepare`] returns: a
//! scenario validated once, with its typed parts (the robust MPC problem
//! [`mpc::RmpcConfig`], the mode table, the true plant of eq. (2)
//! discretized once per mode, $\mathcal S$ and $\mathcal U$, the estimator
//! and the disturbance with any replay rows read once, and the
//! [`LoopSetup`]). [`Experiment::build_tables`] is the one build path of the
//! offline [`Tables`]; [`Experiment::run`] runs controllers
//! ([`ControllerSpec`]: Algorithm 1 with a selection rule, or a fixed mode)
//! in closed loop on those tables with one infeasible-start rule
//! ([`is_infeasible_start`](crate::closed_loop::is_infeasible_start)): a run whose first problem is infeasible stops
//! at step 0 (unless the spec allows it), and a fault at step 0 (an estimate
//! fault or a capped solve) is not an infeasible start. `rmpc simulate`,
//! `rmpc qp`, `rmpc sets`, campaigns, `cargo xtask fixtures` and the Python
//! package all go through it.
//!
//! The timed region of a step (`step_time_us`) is the controller's step
//! alone, into reused buffers: the loop allocates nothing inside it (the
//! `alloc` test of `tests` counts it for every controller kind).

mod prepare;

pub use prepare::{MAGNITUDE_LIMIT, PRODUCT_LIMIT};

use std::sync::Arc;

use anytime::{
    Calibration, Controller, ControllerOptions, Exclusion, Mode, Parallelism, ProgressFn,
    SelectionRule, Tables, TablesOptions,
};
use faer::ColRef;
use mpc::{RmpcConfig, TerminalStore};

use crate::closed_loop::{
    ControllerId, LoopSetup, Run, Stopwatch, WallClock, run_closed_loop_with,
};
use crate::error::Error;
use crate::estimator::{Disturbance, Estimator};
use crate::faults::FaultDraws;
use crate::plant::Plant;
use crate::scenario::{Scenario, ScenarioError};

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
}

/// A controller to run in closed loop.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct ControllerSpec {
    /// Algorithm 1 ([`ControllerId::Anytime`]) or a fixed mode.
    pub id: ControllerId,
    /// The selection rule of Algorithm 1 (ignored by a fixed mode).
    pub selection: SelectionRule,
    /// How a step solves its per-mode problems.
    pub parallelism: Parallelism,
    /// Run on from an infeasible first step (Theorem 2 does not apply)
    /// instead of stopping at step 0.
    pub allow_infeasible_start: bool,
}

impl ControllerSpec {
    /// Algorithm 1 with the paper's rule, sequential solves.
    pub fn anytime() -> Self {
        ControllerSpec {
            id: ControllerId::Anytime,
            selection: SelectionRule::default(),
            parallelism: Parallelism::Sequential,
            allow_infeasible_start: false,
        }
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
    /// With a parallelism of the per-mode solves.
    #[must_use]
    pub fn with_parallelism(mut self, p: Parallelism) -> Self {
        self.parallelism = p;
        self
    }
    /// Whether to run on from an infeasible first step.
    #[must_use]
    pub fn with_allow_infeasible_start(mut self, on: bool) -> Self {
        self.allow_infeasible_start = on;
        self
    }
}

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

/// A controller that was not run, and why.
#[derive(Debug, Clone, Copy, PartialEq)]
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

/// What became of one controller of [`Experiment::run_one`].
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

/// The runs of [`Experiment::run`].
#[derive(Debug, Clone)]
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
    /// ([`ControllerSpec::allow_infeasible_start`]); Theorem 2 does not
    /// apply to them.
    pub infeasible_start: Vec<ControllerId>,
}

impl Trace {
    /// The run of a controller.
    pub fn run(&self, id: ControllerId) -> Option<&Run> {
        self.runs.iter().find(|r| r.controller == id)
    }

    /// An empty trace of `exp` on `tables`, to which [`Trace::push`] adds.
    pub fn new(exp: &Experiment, tables: &Tables) -> Self {
        Trace {
            scenario: exp.scenario.clone(),
            runs: Vec::new(),
            skipped: Vec::new(),
            exclusions: tables.excluded().to_vec(),
            infeasible_start: Vec::new(),
        }
    }

    /// Adds an outcome.
    pub fn push(&mut self, o: Outcome) {
        match o {
            Outcome::Ran { run, infeasible_start } => {
                if infeasible_start {
                    self.infeasible_start.push(run.controller);
                }
                self.runs.push(run);
            }
            Outcome::Skipped(s) => self.skipped.push(s),
        }
    }
}

impl Experiment {
    /// The scenario (validated; with any overrides applied).
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }
    /// The robust MPC problem apart from the modes.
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
        prepare::check_x0(&self.setup.state_set, x0)?;
        self.scenario.x0 = x0.to_vec();
        self.setup.x0 = crate::scenario::to_col(x0);
        Ok(self)
    }

    /// Builds the offline tables (the one build path of the offline data).
    ///
    /// # Errors
    /// [`Error::Anytime`] with [`anytime::Error::AllModesExcluded`] when no
    /// mode remains (the exclusions say which set is empty for each), other
    /// offline failures.
    pub fn build_tables(
        &self,
        store: Option<Arc<dyn TerminalStore>>,
        on_progress: Option<Arc<ProgressFn>>,
    ) -> Result<Tables, Error> {
        let mut topts = TablesOptions::default();
        topts.store = store;
        topts.on_progress = on_progress;
        Ok(Tables::build(&self.config, &self.modes, &topts)?)
    }

    /// The fingerprint of this experiment's offline problem (configuration
    /// and mode table, [`anytime::problem_fingerprint`]): the one a tables
    /// file must carry to be used for it. Closed-loop settings (seed, x0,
    /// steps, α, the estimator) do not enter it.
    ///
    /// # Errors
    /// [`Error::Artifact`] if the configuration cannot be serialized.
    pub fn fingerprint(&self) -> Result<String, Error> {
        Ok(anytime::problem_fingerprint(&self.config, &self.modes)?)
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
    /// steps each way): what [`Parallelism::Auto`] resolves to. Resolve it
    /// once and run every controller with [`Calibration::choice`], instead of
    /// letting each controller calibrate at its own `prime`.
    ///
    /// # Errors
    /// A controller that cannot be set up.
    pub fn calibrate(&self, tables: &Arc<Tables>) -> Result<Calibration, Error> {
        let mut ctrl = Controller::new(tables.clone(), self.controller_options(Parallelism::Auto))?;
        Ok(ctrl.calibrate(self.setup.x0.as_ref(), anytime::CALIBRATION_STEPS)?)
    }

    /// Runs `controllers` in closed loop on `tables` (built by
    /// [`Experiment::build_tables`] of this experiment, or of one that
    /// differs only in closed-loop settings), each on the same random
    /// streams, in the order given.
    ///
    /// # Errors
    /// A controller that cannot be set up.
    pub fn run(
        &self,
        tables: &Arc<Tables>,
        controllers: &[ControllerSpec],
    ) -> Result<Trace, Error> {
        let mut trace = Trace::new(self, tables);
        for spec in controllers {
            trace.push(self.run_one(tables, spec)?);
        }
        Ok(trace)
    }

    /// One controller of [`Experiment::run`], timed by the wall clock.
    ///
    /// # Errors
    /// As [`Experiment::run`].
    pub fn run_one(&self, tables: &Arc<Tables>, spec: &ControllerSpec) -> Result<Outcome, Error> {
        self.run_one_timed(tables, spec, &mut WallClock::default())
    }

    /// [`Experiment::run_one`] with the timed region of every step measured
    /// by `clock` (which sees exactly the region `step_time_us` reports).
    ///
    /// # Algorithm
    /// Algorithm 1 (or one mode's robust MPC) through
    /// [`anytime::Controller`], primed at $x_0$; the true plant by eq. (2)
    /// with the delay of the mode in force. A fixed mode excluded offline is
    /// skipped; a first step that [`is_infeasible_start`](crate::closed_loop::is_infeasible_start) stops the run
    /// unless the spec allows it.
    ///
    /// # Errors
    /// As [`Experiment::run`].
    pub fn run_one_timed(
        &self,
        tables: &Arc<Tables>,
        spec: &ControllerSpec,
        clock: &mut dyn Stopwatch,
    ) -> Result<Outcome, Error> {
        let copts = self.controller_options(spec.parallelism).with_selection(spec.selection);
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
        let mut setup = self.setup.clone();
        setup.initial_mode = ctrl.initial_mode();
        // Offline preparation: warm-start every problem near x0, so that
        // step 0 is not a cold solve.
        ctrl.prime(setup.x0.as_ref());
        let stop = !spec.allow_infeasible_start;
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
    let mut best: Option<(usize, mpc::Infeasibility)> = None;
    for mode in 0..tables.modes().len() {
        if only.is_some_and(|m| m != mode) {
            continue;
        }
        let Some(qp) = tables.qp(current, mode) else { continue };
        let d = qp.infeasibility(x_hat, setup.u_prev.as_ref(), eps_k)?;
        if let Some(d) = d
            && best.is_none_or(|(_, b)| d.violation < b.violation)
        {
            best = Some((mode, d));
        }
    }
    Ok(best)
}
