//! The controller of Algorithm 1.
//!
//! This module owns [`Controller`]: construction of all offline data (one
//! `mpc::ModeData` per mode, one `mpc::CondensedQp` and one QP solver per
//! pair (δ_k, δ) of current and candidate mode) and the online step, which
//! solves $\mathbb P_{\delta,\varepsilon}(\hat x_k, \delta_k, \varepsilon_k,
//! u_{k-1})$ for every mode and picks
//! $\arg\min_{(\delta,\varepsilon)} J^\star_{\delta,\varepsilon} + \alpha\,\pi(\delta)$.

use crate::error::{Error, Exclusion, Result};
use crate::mode::Mode;
use crate::step::{Decision, ModeOutcome, Step};
use faer::{Col, ColRef};
use mpc::{
    ClarabelQp, CondensedQp, ModeData, MpcSolution, Progress, QpForm, QpSolver, QpStatus,
    RmpcConfig, TerminalStore,
};
use rayon::prelude::*;
use std::sync::{Arc, Mutex};
use std::time::Instant;

/// How the per-mode problems of one step are solved.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Parallelism {
    /// One after the other on the calling thread.
    Sequential,
    /// On rayon's global pool, one task per mode.
    #[default]
    Rayon,
}

/// Construction options of a [`Controller`].
#[derive(Clone, Default)]
pub struct Options {
    /// How a step solves its per-mode problems.
    pub parallelism: Parallelism,
    /// Which form the clarabel backend poses (`None`: the backend's default).
    pub qp_form: Option<QpForm>,
    /// Cache of terminal sets, shared across controllers.
    pub store: Option<Arc<dyn TerminalStore>>,
}

impl std::fmt::Debug for Options {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Options")
            .field("parallelism", &self.parallelism)
            .field("qp_form", &self.qp_form)
            .field("store", &self.store.is_some())
            .finish()
    }
}

/// One candidate mode's problem for a fixed current mode.
struct Pair {
    mode: usize,
    qp: CondensedQp,
    solver: Box<dyn QpSolver>,
}

/// The controller of Algorithm 1 (or, with one mode, the fixed-mode robust MPC).
pub struct Controller {
    modes: Vec<Mode>,
    alpha: f64,
    data: Vec<Option<ModeData>>,
    excluded: Vec<Exclusion>,
    /// `pairs[c]`: the problems of every surviving mode when the current mode is `c`
    /// (empty for modes that can never be current).
    pairs: Vec<Vec<Pair>>,
    parallelism: Parallelism,
    current: usize,
    u_prev: Col<f64>,
    last: Option<MpcSolution>,
}

const _: () = {
    const fn assert_send<T: Send>() {}
    assert_send::<Controller>();
};

impl std::fmt::Debug for Controller {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Controller")
            .field("modes", &self.modes)
            .field("alpha", &self.alpha)
            .field("excluded", &self.excluded)
            .field("current", &self.current)
            .finish_non_exhaustive()
    }
}

fn validate_modes(cfg: &RmpcConfig, modes: &[Mode], alpha: f64) -> Result<()> {
    if modes.is_empty() {
        return Err(Error::NoModes);
    }
    if !(alpha.is_finite() && alpha >= 0.0) {
        return Err(Error::BadAlpha { alpha });
    }
    for (index, m) in modes.iter().enumerate() {
        if !(m.delay.is_finite() && (0.0..=cfg.period).contains(&m.delay)) {
            let reason = "must lie in [0, T]";
            return Err(Error::BadMode { index, field: "delay", value: m.delay, reason });
        }
        if !(m.eps.is_finite() && m.eps >= 0.0) {
            let reason = "must be finite and non-negative";
            return Err(Error::BadMode { index, field: "eps", value: m.eps, reason });
        }
        if !(m.penalty.is_finite() && m.penalty >= 0.0) {
            let reason = "must be finite and non-negative";
            return Err(Error::BadMode { index, field: "penalty", value: m.penalty, reason });
        }
    }
    Ok(())
}

impl Controller {
    /// Builds all offline data for the mode table `modes` and starts in
    /// `initial_mode` with previous input `u_prev` (Algorithm 1, lines 1–2).
    ///
    /// # Errors
    /// [`Error::NoModes`], [`Error::BadMode`], [`Error::BadAlpha`],
    /// [`Error::InitialModeOutOfRange`], [`Error::BadInitialInput`];
    /// [`Error::AllModesExcluded`] when every mode has an empty set;
    /// [`Error::Mpc`] when an offline computation fails otherwise.
    pub fn new(
        cfg: &RmpcConfig,
        modes: &[Mode],
        alpha: f64,
        initial_mode: usize,
        u_prev: ColRef<'_, f64>,
        options: &Options,
    ) -> Result<Self> {
        Self::with_progress(cfg, modes, alpha, initial_mode, u_prev, options, &|_, _| {})
    }

    /// [`Controller::new`] that reports the offline work of each mode
    /// (`on_progress(mode_index, progress)`, possibly from several threads).
    ///
    /// # Errors
    /// As [`Controller::new`].
    pub fn with_progress(
        cfg: &RmpcConfig,
        modes: &[Mode],
        alpha: f64,
        initial_mode: usize,
        u_prev: ColRef<'_, f64>,
        options: &Options,
        on_progress: &(dyn Fn(usize, &Progress) + Sync),
    ) -> Result<Self> {
        validate_modes(cfg, modes, alpha)?;
        if initial_mode >= modes.len() {
            return Err(Error::InitialModeOutOfRange { index: initial_mode, modes: modes.len() });
        }
        let nu = cfg.plant.nu();
        if u_prev.nrows() != nu || !u_prev.is_all_finite() {
            return Err(Error::BadInitialInput { expected: nu });
        }
        let store = options.store.as_deref();
        // Modes are independent offline: build them on rayon's pool.
        let built: Vec<(usize, mpc::Result<ModeData>)> = modes
            .par_iter()
            .enumerate()
            .map(|(i, m)| {
                let mut report = |p: &Progress| on_progress(i, p);
                (i, ModeData::build(cfg, m.delay, m.eps, store, &mut report))
            })
            .collect();
        let mut data = Vec::with_capacity(modes.len());
        let mut excluded = Vec::new();
        for (mode, res) in built {
            match res {
                Ok(d) => data.push(Some(d)),
                Err(mpc::Error::EmptySet { stage, row, violation, .. }) => {
                    excluded.push(Exclusion { mode, stage, row, violation });
                    data.push(None);
                }
                Err(source) => return Err(Error::Mpc { mode, source }),
            }
        }
        if data.iter().all(Option::is_none) {
            return Err(Error::AllModesExcluded { exclusions: excluded });
        }
        // The initial mode may itself be excluded as a target; its model is
        // still needed for the first prediction step.
        let initial_model = match &data[initial_mode] {
            Some(d) => FirstStep::Data(d),
            None => FirstStep::Built(
                mpc::ExpandedLti::new(
                    &mpc::discretize(&cfg.plant, cfg.period, modes[initial_mode].delay)
                        .map_err(|source| Error::Mpc { mode: initial_mode, source })?,
                ),
                modes[initial_mode].eps,
            ),
        };
        let surviving: Vec<usize> = (0..modes.len()).filter(|&i| data[i].is_some()).collect();
        let mut rows: Vec<(usize, usize)> = Vec::new();
        for c in 0..modes.len() {
            if c == initial_mode || data[c].is_some() {
                for &t in &surviving {
                    rows.push((c, t));
                }
            }
        }
        let form = options.qp_form;
        let built_pairs: Vec<(usize, Result<Pair>)> = rows
            .par_iter()
            .map(|&(c, t)| {
                let target = data[t].as_ref().expect("surviving modes have data");
                let qp = match (&data[c], c == initial_mode) {
                    (Some(first), _) => CondensedQp::build(first, target, cfg),
                    (None, true) => match &initial_model {
                        FirstStep::Built(model, eps_k) => {
                            CondensedQp::build_with_first_model(model, *eps_k, target, cfg)
                        }
                        FirstStep::Data(d) => CondensedQp::build(d, target, cfg),
                    },
                    (None, false) => unreachable!("only the initial mode may lack data"),
                };
                let pair = qp
                    .and_then(|qp| {
                        let solver = match form {
                            Some(f) => ClarabelQp::new(&qp, f),
                            None => ClarabelQp::new(&qp, QpForm::default()),
                        }?;
                        Ok(Pair { mode: t, qp, solver: Box::new(solver) as Box<dyn QpSolver> })
                    })
                    .map_err(|source| Error::Mpc { mode: t, source });
                (c, pair)
            })
            .collect();
        let mut pairs: Vec<Vec<Pair>> = (0..modes.len()).map(|_| Vec::new()).collect();
        for (c, p) in built_pairs {
            pairs[c].push(p?);
        }
        Ok(Controller {
            modes: modes.to_vec(),
            alpha,
            data,
            excluded,
            pairs,
            parallelism: options.parallelism,
            current: initial_mode,
            u_prev: u_prev.to_owned(),
            last: None,
        })
    }

    /// The fixed-mode robust MPC of one mode: the same controller with a
    /// one-entry table, starting in that mode.
    ///
    /// # Errors
    /// As [`Controller::new`].
    pub fn fixed_mode(
        cfg: &RmpcConfig,
        mode: Mode,
        u_prev: ColRef<'_, f64>,
        options: &Options,
    ) -> Result<Self> {
        Controller::new(cfg, &[mode], 0.0, 0, u_prev, options)
    }

    /// The mode table.
    pub fn modes(&self) -> &[Mode] {
        &self.modes
    }

    /// α.
    pub fn alpha(&self) -> f64 {
        self.alpha
    }

    /// Modes removed at construction, with the reason.
    pub fn excluded(&self) -> &[Exclusion] {
        &self.excluded
    }

    /// Offline data of mode `i` (`None` if it was excluded).
    ///
    /// # Panics
    /// If `i` is out of range.
    #[track_caller]
    pub fn mode_data(&self, i: usize) -> Option<&ModeData> {
        self.data[i].as_ref()
    }

    /// The condensed QP solved for candidate mode `target` when the current
    /// mode is `current`, if that pair exists.
    pub fn qp(&self, current: usize, target: usize) -> Option<&CondensedQp> {
        self.pairs.get(current)?.iter().find(|p| p.mode == target).map(|p| &p.qp)
    }

    /// The current mode $(\delta_k, \varepsilon_k)$.
    pub fn current_mode(&self) -> usize {
        self.current
    }

    /// The input applied at the previous step, $u_{k-1}$.
    pub fn previous_input(&self) -> ColRef<'_, f64> {
        self.u_prev.as_ref()
    }

    /// The full solution of the mode chosen at the last step.
    pub fn last_solution(&self) -> Option<&MpcSolution> {
        self.last.as_ref()
    }

    /// Sets how steps solve their per-mode problems.
    pub fn set_parallelism(&mut self, p: Parallelism) {
        self.parallelism = p;
    }

    /// Restarts the closed loop in `mode` with previous input `u_prev`, keeping
    /// all offline data.
    ///
    /// # Errors
    /// [`Error::InitialModeOutOfRange`] if `mode` has no problems (out of
    /// range, or excluded and not the mode the controller was built to start
    /// in); [`Error::BadInitialInput`].
    pub fn reset(&mut self, mode: usize, u_prev: ColRef<'_, f64>) -> Result<()> {
        if mode >= self.modes.len() || self.pairs[mode].is_empty() {
            return Err(Error::InitialModeOutOfRange { index: mode, modes: self.modes.len() });
        }
        if u_prev.nrows() != self.u_prev.nrows() || !u_prev.is_all_finite() {
            return Err(Error::BadInitialInput { expected: self.u_prev.nrows() });
        }
        self.current = mode;
        self.u_prev = u_prev.to_owned();
        self.last = None;
        Ok(())
    }

    /// One step of Algorithm 1 for the estimate `x_hat` (produced in the
    /// current mode): solves every surviving mode's problem, applies the
    /// argmin of $J^\star + \alpha\pi(\delta)$ (ties: lowest index) and moves
    /// to that mode. On [`Decision::NoneFeasible`] the state is unchanged.
    ///
    /// # Panics
    /// If `x_hat` has the wrong length.
    #[track_caller]
    pub fn step(&mut self, x_hat: ColRef<'_, f64>) -> Step {
        let start = Instant::now();
        let eps_k = self.modes[self.current].eps;
        let u_prev = self.u_prev.as_ref();
        let solve = |p: &mut Pair| -> (usize, MpcSolution) {
            (p.mode, p.qp.solve(p.solver.as_mut(), x_hat, u_prev, eps_k))
        };
        let row = &mut self.pairs[self.current];
        let solutions: Vec<(usize, MpcSolution)> = match self.parallelism {
            Parallelism::Sequential => row.iter_mut().map(solve).collect(),
            Parallelism::Rayon => row.par_iter_mut().map(solve).collect(),
        };
        let mut best: Option<(usize, f64)> = None;
        let mut outcomes = Vec::with_capacity(solutions.len());
        for (mode, sol) in &solutions {
            let solved = sol.status == QpStatus::Solved;
            let total = if solved {
                sol.cost + self.alpha * self.modes[*mode].penalty
            } else {
                f64::INFINITY
            };
            if solved && best.is_none_or(|(_, b)| total < b) {
                best = Some((*mode, total));
            }
            outcomes.push(ModeOutcome {
                mode: *mode,
                status: sol.status,
                cost: sol.cost,
                total,
                elapsed: sol.elapsed,
            });
        }
        let current_mode = self.current;
        let decision = match best {
            Some((mode, _)) => {
                let sol = solutions
                    .into_iter()
                    .find(|(m, _)| *m == mode)
                    .map(|(_, s)| s)
                    .expect("the best mode was solved");
                let input = sol.first_input.clone();
                self.current = mode;
                self.u_prev = input.clone();
                self.last = Some(sol);
                Decision::Apply { mode, input }
            }
            None => Decision::NoneFeasible,
        };
        Step { decision, current_mode, modes: outcomes, elapsed: start.elapsed() }
    }
}

/// The first prediction step's model when the current mode has no data.
enum FirstStep<'a> {
    Data(&'a ModeData),
    Built(mpc::ExpandedLti, f64),
}

/// Wraps an `FnMut` progress callback (e.g. one that updates a progress bar)
/// in a mutex so that [`Controller::with_progress`] can call it from the
/// threads that build the modes.
pub fn synchronized<F: FnMut(usize, &Progress) + Send>(f: F) -> impl Fn(usize, &Progress) + Sync {
    let m = Mutex::new(f);
    move |i, p| {
        if let Ok(mut g) = m.lock() {
            g(i, p)
        }
    }
}
