//! The offline tables of Algorithm 1 as one value.
//!
//! This module owns [`Tables`]: everything the online step needs, computed
//! once from an [`RmpcConfig`] and a mode table (Algorithm 1, line 1): for
//! every mode its [`ModeData`] (eq. 2, 8, 11, 10/14, 13) or a typed
//! [`Exclusion`], and for every pair (current mode, candidate mode) the
//! condensed QP of problem (9) with its solver set-up. `Tables` is
//! immutable, `Send + Sync`, and meant to be shared by [`Arc`] among any
//! number of [`Controller`](crate::Controller)s — Algorithm 1 and every
//! fixed-mode baseline of a simulation, or the runs of a campaign — which
//! only add their own per-pair workspaces.

use std::ops::ControlFlow;
use std::sync::Arc;

use mpc::{CondensedQp, DualSetup, ModeData, Progress, RmpcConfig, TerminalStore};
use rayon::prelude::*;

use crate::error::{Error, Exclusion, Result};
use crate::mode::Mode;
use crate::operating::OperatingPoint;

/// A progress callback for offline work: `(mode index, progress)`, possibly
/// called from several threads at once. Returning
/// [`ControlFlow::Break`] cancels the build ([`Error::Cancelled`]).
pub type ProgressFn = dyn Fn(usize, &Progress) -> ControlFlow<()> + Send + Sync;

/// Options of [`Tables::build`].
///
/// `#[non_exhaustive]`: start from [`TablesOptions::default`] and set fields
/// or use the `with_*` methods, so that new fields do not break your code.
#[derive(Clone, Default)]
#[non_exhaustive]
pub struct TablesOptions {
    /// Cache of terminal sets, shared across builds (`None`: compute every set).
    pub store: Option<Arc<dyn TerminalStore>>,
    /// Progress of the per-mode offline work (`None`: silent).
    pub on_progress: Option<Arc<ProgressFn>>,
}

impl TablesOptions {
    /// With a terminal-set cache.
    #[must_use]
    pub fn with_store(mut self, store: Arc<dyn TerminalStore>) -> Self {
        self.store = Some(store);
        self
    }

    /// With a progress callback.
    #[must_use]
    pub fn with_progress(mut self, f: Arc<ProgressFn>) -> Self {
        self.on_progress = Some(f);
        self
    }
}

impl std::fmt::Debug for TablesOptions {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TablesOptions")
            .field("store", &self.store.is_some())
            .field("on_progress", &self.on_progress.is_some())
            .finish()
    }
}

/// The condensed QP of one (current, candidate) mode pair and its dual
/// active-set set-up (Cholesky factor, scaled rows, parametric maps).
#[derive(Debug)]
pub(crate) struct PairTable {
    /// The candidate mode.
    pub(crate) mode: usize,
    pub(crate) qp: CondensedQp,
    pub(crate) dual: Arc<DualSetup>,
}

/// The offline tables of Algorithm 1 for one configuration and mode table.
///
/// # Example
/// ```
/// use anytime::{Controller, ControllerOptions, Mode, Tables, TablesOptions};
/// use faer::{col, mat, Mat};
/// use mpc::{ContinuousLti, Feedback, RmpcConfig, TerminalChoice, TerminalOptions};
/// use polytope::{Norm, Point, Polytope, Tol};
/// use std::sync::Arc;
///
/// let cfg = RmpcConfig {
///     plant: ContinuousLti::new(mat![[0.0]], mat![[1.0]]).unwrap().into(),
///     period: 0.1,
///     constraints: Polytope::from_bounds(col![-1.0, -1.0].as_ref(), col![1.0, 1.0].as_ref()).unwrap(),
///     disturbance: Arc::new(Point::origin(1)),
///     error_norm: Norm::Inf,
///     q: mat![[1.0]],
///     r: mat![[0.1]],
///     rate: mat![[0.0]],
///     mixed: Default::default(),
///     horizon: 5,
///     feedback: Feedback::Lqr { q: Mat::identity(2, 2), r: mat![[1.0]] },
///     terminal: TerminalOptions { choice: TerminalChoice::MaxRpiLqr, ..Default::default() },
///     tol: Tol::DEFAULT,
/// };
/// let modes = [Mode::new(0.05, 0.01, 1.0), Mode::new(0.01, 0.05, 0.2)];
/// let tables = Arc::new(Tables::build(&cfg, &modes, &TablesOptions::default()).unwrap());
/// // Algorithm 1 and a fixed-mode baseline share the same offline data.
/// let anytime = Controller::new(tables.clone(), ControllerOptions::default()).unwrap();
/// let fixed = Controller::fixed_mode(tables.clone(), 0, ControllerOptions::default()).unwrap();
/// assert_eq!((anytime.tables().modes().len(), fixed.current_mode()), (2, 0));
/// // ε = 0.05 leaves no room in |x| ≤ 1 here: mode 1 is excluded, with the reason.
/// assert_eq!(tables.excluded().iter().map(|x| x.mode).collect::<Vec<_>>(), [1]);
/// println!("{}", tables.excluded()[0].cause);
/// ```
#[derive(Debug)]
pub struct Tables {
    pub(crate) cfg: RmpcConfig,
    pub(crate) modes: Vec<Mode>,
    pub(crate) data: Vec<Option<ModeData>>,
    pub(crate) excluded: Vec<Exclusion>,
    /// `pairs[c]`: the problems of every surviving mode when the current
    /// mode is `c` (every mode can be current: an excluded one only at the
    /// first step).
    pub(crate) pairs: Vec<Vec<PairTable>>,
    /// The set-point $(x_s, u_s)$ the problem is posed around (`None`: the
    /// origin, the paper's regulation problem).
    pub(crate) operating: Option<OperatingPoint>,
}

const _: () = {
    const fn assert_send_sync<T: Send + Sync>() {}
    assert_send_sync::<Tables>();
};

pub(crate) fn validate_modes(cfg: &RmpcConfig, modes: &[Mode]) -> Result<()> {
    if modes.is_empty() {
        return Err(Error::NoModes);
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
        if let Some(shape) = &m.shape {
            shape
                .validate(cfg.plant.nx())
                .map_err(|source| Error::BadErrorShape { index, source })?;
        }
    }
    Ok(())
}

impl Tables {
    /// Builds the tables: every mode's data on rayon's pool, then the
    /// condensed QP of every (current, candidate) pair.
    ///
    /// # Errors
    /// [`Error::NoModes`], [`Error::BadMode`]; [`Error::AllModesExcluded`]
    /// when every mode has an empty set; [`Error::Cancelled`] when the
    /// progress callback breaks; [`Error::Mpc`] when an offline computation
    /// fails otherwise.
    pub fn build(cfg: &RmpcConfig, modes: &[Mode], options: &TablesOptions) -> Result<Tables> {
        Self::build_at(cfg, modes, None, options)
    }

    /// [`Tables::build`] for regulation to a set-point: `cfg` is the problem
    /// in deviation coordinates (its $\mathcal Z$ is $(\mathcal S - x_s)
    /// \times (\mathcal U - u_s)$; the error and disturbance sets, the
    /// weights and the plant as for the raw problem), and `operating` is
    /// $(x_s, u_s)$, which must be a steady state of every mode's delayed
    /// model ([`OperatingPoint::check`]). The tables carry it
    /// ([`Tables::operating_point`], the tables file and its fingerprint),
    /// and a [`Controller`](crate::Controller) on them takes and returns
    /// raw estimates and inputs. `None` is [`Tables::build`].
    ///
    /// # Errors
    /// As [`Tables::build`]; [`Error::BadOperatingPoint`].
    pub fn build_at(
        cfg: &RmpcConfig,
        modes: &[Mode],
        operating: Option<OperatingPoint>,
        options: &TablesOptions,
    ) -> Result<Tables> {
        validate_modes(cfg, modes)?;
        if let Some(op) = &operating {
            op.check(cfg, modes)?;
        }
        let store = options.store.as_deref();
        let built: Vec<(usize, mpc::Result<ModeData>)> = modes
            .par_iter()
            .enumerate()
            .map(|(i, m)| {
                let mut report = |p: &Progress| match &options.on_progress {
                    Some(f) => f(i, p),
                    None => ControlFlow::Continue(()),
                };
                let shape = m.error_shape(cfg);
                (i, ModeData::build_with_shape(cfg, m.delay, m.eps, &shape, store, &mut report))
            })
            .collect();
        let mut data = Vec::with_capacity(modes.len());
        let mut excluded = Vec::new();
        for (mode, res) in built {
            match res {
                Ok(d) => data.push(Some(d)),
                Err(mpc::Error::EmptySet { stage, cause, diagnostics }) => {
                    excluded.push(Exclusion { mode, stage, cause, diagnostics: *diagnostics });
                    data.push(None);
                }
                Err(mpc::Error::Cancelled) => return Err(Error::Cancelled),
                Err(source) => return Err(Error::Mpc { mode, source }),
            }
        }
        if data.iter().all(Option::is_none) {
            return Err(Error::AllModesExcluded { exclusions: excluded });
        }
        let surviving: Vec<usize> = (0..modes.len()).filter(|&i| data[i].is_some()).collect();
        // The first prediction step of an excluded current mode still needs
        // its model (it can be the initial mode).
        let first_models: Vec<Option<mpc::ExpandedLti>> = (0..modes.len())
            .map(|c| match &data[c] {
                Some(_) => Ok(None),
                None => cfg
                    .plant
                    .delayed(cfg.period, modes[c].delay)
                    .map(|d| Some(mpc::ExpandedLti::new(&d)))
                    .map_err(|source| Error::Mpc { mode: c, source }),
            })
            .collect::<Result<_>>()?;
        let rows: Vec<(usize, usize)> =
            (0..modes.len()).flat_map(|c| surviving.iter().map(move |&t| (c, t))).collect();
        let built_pairs: Vec<(usize, Result<PairTable>)> = rows
            .par_iter()
            .map(|&(c, t)| {
                let Some(target) = data[t].as_ref() else {
                    return (c, Err(Error::NoModes));
                };
                let qp = match (&data[c], &first_models[c]) {
                    (Some(first), _) => CondensedQp::build(first, target, cfg),
                    (None, Some(model)) => {
                        let shape = modes[c].error_shape(cfg);
                        CondensedQp::build_with_first_shape(
                            model,
                            (modes[c].eps, &shape),
                            target,
                            cfg,
                        )
                    }
                    (None, None) => return (c, Err(Error::NoModes)),
                };
                let pair = qp.map_err(|source| Error::Mpc { mode: t, source }).and_then(|qp| {
                    let dual = DualSetup::for_condensed(&qp)
                        .map_err(|source| Error::Dual { mode: t, source })?;
                    Ok(PairTable { mode: t, qp, dual })
                });
                (c, pair)
            })
            .collect();
        let mut pairs: Vec<Vec<PairTable>> = (0..modes.len()).map(|_| Vec::new()).collect();
        for (c, p) in built_pairs {
            pairs[c].push(p?);
        }
        Ok(Tables { cfg: cfg.clone(), modes: modes.to_vec(), data, excluded, pairs, operating })
    }

    /// The configuration the tables were built from.
    pub fn config(&self) -> &RmpcConfig {
        &self.cfg
    }

    /// The set-point $(x_s, u_s)$ the problem is posed around, if any
    /// ([`Tables::build_at`]): the configuration's $\mathcal Z$, the QPs,
    /// the terminal sets and the plans are in the deviations from it.
    pub fn operating_point(&self) -> Option<&OperatingPoint> {
        self.operating.as_ref()
    }

    /// The mode table.
    pub fn modes(&self) -> &[Mode] {
        &self.modes
    }

    /// Modes removed offline, with the reason.
    pub fn excluded(&self) -> &[Exclusion] {
        &self.excluded
    }

    /// The exclusion of mode `i`, if it was excluded.
    pub fn exclusion(&self, i: usize) -> Option<&Exclusion> {
        self.excluded.iter().find(|x| x.mode == i)
    }

    /// Offline data of mode `i` (`None` if it was excluded or is out of range).
    pub fn mode_data(&self, i: usize) -> Option<&ModeData> {
        self.data.get(i)?.as_ref()
    }

    /// The condensed QP solved for candidate mode `target` when the current
    /// mode is `current`, if that pair exists.
    pub fn qp(&self, current: usize, target: usize) -> Option<&CondensedQp> {
        self.pairs.get(current)?.iter().find(|p| p.mode == target).map(|p| &p.qp)
    }

    /// The candidate modes of current mode `current`, in slot order.
    pub(crate) fn pairs(&self, current: usize) -> &[PairTable] {
        self.pairs.get(current).map_or(&[], Vec::as_slice)
    }
}
