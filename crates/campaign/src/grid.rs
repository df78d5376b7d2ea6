//! The grid of a campaign: the `[grid]` table of a campaign file, its axes,
//! its validation against the base scenario, its cells in grid order, and
//! the scenario (prepared once) of every cell and seed.
//!
//! This module owns [`GridSpec`] and [`X0Box`] (the table as written),
//! [`Axis`] (the names of the axes, in the tables and the figures), [`Cell`]
//! (one point of the grid, with its estimator model typed, parsed once when
//! the campaign is read) and the expansion of a grid into cells and
//! scenarios. The rest of a campaign file and the validated
//! [`Campaign`](crate::Campaign) are the module `spec`'s, which builds on
//! this one.

use std::collections::BTreeMap;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use sim::Experiment;
use sim::scenario::{EstimatorSpec, Scenario};

use crate::error::{CampaignError, R, invalid};

/// The grid axes; an absent axis has the base scenario's one value (so the
/// default, an absent `[grid]` table, is one run per controller).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GridSpec {
    /// Values of α.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub alpha: Option<Vec<f64>>,
    /// Factors on every mode's ε (exclusive with `eps`); a mode with a
    /// vector ε (a box) has every radius scaled.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub eps_scale: Option<Vec<f64>>,
    /// Per value, each mode's ε (exclusive with `eps_scale`), one number per
    /// mode: for a mode with a vector ε it sets the largest radius and the
    /// others keep their ratios (a vector per mode is not supported yet).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub eps: Option<Vec<Vec<f64>>>,
    /// Per value, each mode's δ.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub delay: Option<Vec<Vec<f64>>>,
    /// Values of the horizon N.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub horizon: Option<Vec<usize>>,
    /// Estimator models by name ([`EstimatorSpec::NAMED`]: `uniform`,
    /// `vertex`, `zero`), as written; the validated campaign holds them
    /// parsed ([`Campaign::estimators`](crate::Campaign::estimators)).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub estimator: Option<Vec<String>>,
    /// Number of seeds per cell (default 1).
    #[serde(default = "one")]
    pub seeds: usize,
    /// First seed (default: the scenario's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed_start: Option<u64>,
    /// Initial modes of Algorithm 1 (1-based; default: the scenario's).
    /// A fixed-mode baseline always starts in its own mode.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub initial_mode: Option<Vec<usize>>,
    /// Initial states (exclusive with `x0_box`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub x0: Option<Vec<Vec<f64>>>,
    /// One initial state per seed, uniform in a box.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub x0_box: Option<X0Box>,
}

fn one() -> usize {
    1
}

impl Default for GridSpec {
    /// No axis, one seed: what an absent `[grid]` table means.
    fn default() -> Self {
        GridSpec {
            alpha: None,
            eps_scale: None,
            eps: None,
            delay: None,
            horizon: None,
            estimator: None,
            seeds: one(),
            seed_start: None,
            initial_mode: None,
            x0: None,
            x0_box: None,
        }
    }
}

/// A box of initial states, sampled once per seed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct X0Box {
    /// Lower corner.
    pub lo: Vec<f64>,
    /// Upper corner.
    pub hi: Vec<f64>,
    /// Seed of the draws (the run's seed is mixed in).
    #[serde(default)]
    pub seed: u64,
}

/// A grid axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Axis {
    /// α.
    Alpha,
    /// The ε list (or scale).
    Eps,
    /// The δ list.
    Delay,
    /// N.
    Horizon,
    /// The estimator model.
    Estimator,
    /// The x0 list.
    X0,
    /// The initial mode of Algorithm 1.
    InitialMode,
}

impl Axis {
    /// All axes in grid order.
    pub const ALL: [Axis; 7] = [
        Axis::Alpha,
        Axis::Eps,
        Axis::Delay,
        Axis::Horizon,
        Axis::Estimator,
        Axis::X0,
        Axis::InitialMode,
    ];

    /// The column name in the tables.
    pub fn name(self) -> &'static str {
        match self {
            Axis::Alpha => "alpha",
            Axis::Eps => "eps_scale",
            Axis::Delay => "delay",
            Axis::Horizon => "horizon",
            Axis::Estimator => "estimator",
            Axis::X0 => "x0",
            Axis::InitialMode => "initial_mode",
        }
    }

    /// The axis of a name (its [`Axis::name`], or `eps` for [`Axis::Eps`]).
    pub(crate) fn parse(s: &str) -> Option<Axis> {
        match s {
            "eps" => Some(Axis::Eps),
            s => Axis::ALL.into_iter().find(|a| a.name() == s),
        }
    }

    /// The position of the axis in [`Axis::ALL`] (and in [`Cell::at`]).
    pub fn index(self) -> usize {
        Axis::ALL.iter().position(|&b| b == self).unwrap_or(0)
    }
}

/// One grid cell: every parameter but the seed (and the x0 drawn per seed).
#[derive(Debug, Clone, PartialEq)]
pub struct Cell {
    /// Index in grid order.
    pub index: usize,
    /// Index of each axis' value, in the order of [`Axis::ALL`].
    pub at: [usize; 7],
    /// α.
    pub alpha: f64,
    /// The factor on ε (1 when `eps` lists are given).
    pub eps_scale: f64,
    /// Each mode's ε.
    pub eps: Vec<f64>,
    /// Each mode's δ.
    pub delay: Vec<f64>,
    /// N.
    pub horizon: usize,
    /// The estimator model (the base scenario's without an estimator axis);
    /// the tables name it by [`EstimatorSpec::name`].
    pub estimator: EstimatorSpec,
    /// x0 of the list (`None` with `x0_box`).
    pub x0: Option<Vec<f64>>,
    /// The initial mode of Algorithm 1 (1-based).
    pub initial_mode: usize,
    /// Index of the offline tables this cell uses (cells that differ only in
    /// α, estimator or x0 share them).
    pub tables: usize,
}

impl Cell {
    /// The label of an axis' value, for tables and figures.
    pub fn label(&self, axis: Axis) -> String {
        match axis {
            Axis::Alpha => fmt_f(self.alpha),
            Axis::Eps => fmt_f(self.eps_scale),
            Axis::Delay => join(&self.delay),
            Axis::Horizon => self.horizon.to_string(),
            Axis::Estimator => self.estimator.name().to_owned(),
            Axis::X0 => self.x0.as_deref().map_or_else(|| "box".into(), join),
            Axis::InitialMode => self.initial_mode.to_string(),
        }
    }
}

/// `v` as shortest round-trip text.
pub fn fmt_f(v: f64) -> String {
    format!("{v}")
}

/// A vector as `a;b;c`.
pub fn join(v: &[f64]) -> String {
    v.iter().map(|x| fmt_f(*x)).collect::<Vec<_>>().join(";")
}

/// The x0 of a seed in the box: uniform, from a ChaCha8 stream seeded by the
/// box's seed and the run's seed.
pub fn sample_box(b: &X0Box, seed: u64) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(b.seed ^ seed.wrapping_mul(0x9E37_79B9_7F4A_7C15));
    b.lo.iter()
        .zip(&b.hi)
        .map(|(&lo, &hi)| if hi > lo { rng.random_range(lo..=hi) } else { lo })
        .collect()
}

impl GridSpec {
    /// Number of values of an axis.
    pub fn axis_len(&self, a: Axis) -> usize {
        match a {
            Axis::Alpha => self.alpha.as_ref().map_or(1, Vec::len),
            Axis::Eps => self
                .eps_scale
                .as_ref()
                .map(Vec::len)
                .or(self.eps.as_ref().map(Vec::len))
                .unwrap_or(1),
            Axis::Delay => self.delay.as_ref().map_or(1, Vec::len),
            Axis::Horizon => self.horizon.as_ref().map_or(1, Vec::len),
            Axis::Estimator => self.estimator.as_ref().map_or(1, Vec::len),
            Axis::X0 => self.x0.as_ref().map_or(1, Vec::len),
            Axis::InitialMode => self.initial_mode.as_ref().map_or(1, Vec::len),
        }
    }

    /// Checks the grid against the base scenario (its number of modes and
    /// states) and parses the estimator axis, once: the values of the
    /// estimator axis, or the base's model when the grid has none.
    ///
    /// # Errors
    /// [`crate::CampaignError::Invalid`] naming the grid field (`grid.…`).
    pub(crate) fn validate(&self, base: &Scenario) -> R<Vec<EstimatorSpec>> {
        self.check_nonempty()?;
        self.check_alpha_and_eps(base.modes.len())?;
        let estimators = self.parse_estimators(base)?;
        if self.seeds == 0 {
            return Err(invalid("grid.seeds", "must be at least 1"));
        }
        self.check_x0_box(base.n())?;
        Ok(estimators)
    }

    /// No axis is given as an empty list.
    fn check_nonempty(&self) -> R<()> {
        let nonempty = |name: &str, len: Option<usize>| match len {
            Some(0) => Err(invalid(format!("grid.{name}"), "must not be empty")),
            _ => Ok(()),
        };
        nonempty("alpha", self.alpha.as_ref().map(Vec::len))?;
        nonempty("eps_scale", self.eps_scale.as_ref().map(Vec::len))?;
        nonempty("eps", self.eps.as_ref().map(Vec::len))?;
        nonempty("delay", self.delay.as_ref().map(Vec::len))?;
        nonempty("horizon", self.horizon.as_ref().map(Vec::len))?;
        nonempty("estimator", self.estimator.as_ref().map(Vec::len))?;
        nonempty("x0", self.x0.as_ref().map(Vec::len))?;
        nonempty("initial_mode", self.initial_mode.as_ref().map(Vec::len))
    }

    /// α and the ε scales are finite and ≥ 0; `eps` and `eps_scale` are not
    /// both given; every `eps` and `delay` list has one entry per mode.
    fn check_alpha_and_eps(&self, modes: usize) -> R<()> {
        let finite_nonnegative = |name: &str, values: &Option<Vec<f64>>| {
            for (i, a) in values.iter().flatten().enumerate() {
                if !(a.is_finite() && *a >= 0.0) {
                    return Err(invalid(
                        format!("grid.{name}[{i}]"),
                        format!("{a} must be finite and ≥ 0"),
                    ));
                }
            }
            Ok(())
        };
        finite_nonnegative("alpha", &self.alpha)?;
        if self.eps_scale.is_some() && self.eps.is_some() {
            return Err(invalid("grid.eps", "give `eps_scale` or `eps`, not both"));
        }
        finite_nonnegative("eps_scale", &self.eps_scale)?;
        for (name, lists) in [("eps", &self.eps), ("delay", &self.delay)] {
            for (i, v) in lists.iter().flatten().enumerate() {
                if v.len() != modes {
                    return Err(invalid(
                        format!("grid.{name}[{i}]"),
                        format!("expected {modes} entries (one per mode), found {}", v.len()),
                    ));
                }
            }
        }
        Ok(())
    }

    /// The estimator models of the axis, each name parsed here, once (the
    /// base scenario's model when the grid has no estimator axis).
    fn parse_estimators(&self, base: &Scenario) -> R<Vec<EstimatorSpec>> {
        let Some(names) = &self.estimator else { return Ok(vec![base.estimator.clone()]) };
        names
            .iter()
            .enumerate()
            .map(|(i, e)| {
                EstimatorSpec::from_name(e).ok_or_else(|| {
                    invalid(
                        format!("grid.estimator[{i}]"),
                        format!(
                            "unknown estimator `{e}` (known: {})",
                            EstimatorSpec::NAMED.join(", ")
                        ),
                    )
                })
            })
            .collect()
    }

    /// `x0` and `x0_box` are not both given; the box has `n` finite entries
    /// per corner and its lower corner is below its upper one.
    fn check_x0_box(&self, n: usize) -> R<()> {
        if self.x0.is_some() && self.x0_box.is_some() {
            return Err(invalid("grid.x0_box", "give `x0` or `x0_box`, not both"));
        }
        let Some(b) = &self.x0_box else { return Ok(()) };
        for (name, v) in [("lo", &b.lo), ("hi", &b.hi)] {
            if v.len() != n {
                return Err(invalid(
                    format!("grid.x0_box.{name}"),
                    format!("expected {n} entries, found {}", v.len()),
                ));
            }
            if let Some(i) = v.iter().position(|x| !x.is_finite()) {
                return Err(invalid(
                    format!("grid.x0_box.{name}"),
                    format!("entry {i} is not finite"),
                ));
            }
        }
        if let Some(i) = (0..n).find(|&i| b.lo[i] > b.hi[i]) {
            return Err(invalid(
                "grid.x0_box.lo",
                format!("lower bound {} exceeds upper bound {} at index {i}", b.lo[i], b.hi[i]),
            ));
        }
        Ok(())
    }
}

/// A validated grid as its expansion reads it: the grid as written, the
/// base scenario, the override of the steps and the estimator models parsed
/// once ([`GridSpec::validate`]).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Expansion<'a> {
    /// The grid as written.
    pub grid: &'a GridSpec,
    /// The base scenario.
    pub base: &'a Scenario,
    /// The campaign's override of the steps.
    pub steps: Option<usize>,
    /// The values of the estimator axis, parsed.
    pub estimators: &'a [EstimatorSpec],
}

impl Expansion<'_> {
    /// Every grid cell, in grid order (α slowest, x0 fastest).
    pub fn cells(&self) -> Vec<Cell> {
        let g = self.grid;
        let base = self.base;
        let alphas = g.alpha.clone().unwrap_or_else(|| vec![base.alpha]);
        let base_eps: Vec<f64> = base.modes.iter().map(|m| m.eps.scale()).collect();
        let eps: Vec<(f64, Vec<f64>)> = match (&g.eps_scale, &g.eps) {
            (Some(sc), _) => {
                sc.iter().map(|&s| (s, base_eps.iter().map(|e| e * s).collect())).collect()
            }
            (None, Some(l)) => l.iter().map(|v| (1.0, v.clone())).collect(),
            (None, None) => vec![(1.0, base_eps)],
        };
        let delays =
            g.delay.clone().unwrap_or_else(|| vec![base.modes.iter().map(|m| m.delay).collect()]);
        let horizons = g.horizon.clone().unwrap_or_else(|| vec![base.horizon]);
        let x0s: Vec<Option<Vec<f64>>> = match (&g.x0, &g.x0_box) {
            (Some(l), _) => l.iter().cloned().map(Some).collect(),
            (None, Some(_)) => vec![None],
            (None, None) => vec![Some(base.x0.clone())],
        };
        let inits = g.initial_mode.clone().unwrap_or_else(|| vec![base.initial_mode]);
        let mut tables: BTreeMap<(usize, usize, usize), usize> = BTreeMap::new();
        let mut cells = Vec::new();
        for (ia, &alpha) in alphas.iter().enumerate() {
            for (ie, (scale, e)) in eps.iter().enumerate() {
                for (id, d) in delays.iter().enumerate() {
                    for (ih, &h) in horizons.iter().enumerate() {
                        for (is, est) in self.estimators.iter().enumerate() {
                            for (ix, x0) in x0s.iter().enumerate() {
                                for (im, &init) in inits.iter().enumerate() {
                                    let next = tables.len();
                                    let t = *tables.entry((ie, id, ih)).or_insert(next);
                                    let cell = Cell {
                                        index: cells.len(),
                                        at: [ia, ie, id, ih, is, ix, im],
                                        alpha,
                                        eps_scale: *scale,
                                        eps: e.clone(),
                                        delay: d.clone(),
                                        horizon: h,
                                        estimator: est.clone(),
                                        x0: x0.clone(),
                                        initial_mode: init,
                                        tables: t,
                                    };
                                    cells.push(cell);
                                }
                            }
                        }
                    }
                }
            }
        }
        cells
    }

    /// Validates (prepares) the scenario of every cell, once.
    pub fn prepare_cells(&self) -> R<Vec<Experiment>> {
        let eps_field = if self.grid.eps.is_some() { "grid.eps" } else { "grid.eps_scale" };
        self.cells().iter().map(|cell| self.check_cell(cell, eps_field)).collect()
    }

    /// The prepared scenario `exp` of a cell for a seed, with x0 drawn from
    /// the box for that seed when the grid has `x0_box` (a point of the box,
    /// which lies in S: only its membership is checked).
    pub fn experiment(&self, exp: &Experiment, cell: &Cell, seed: u64) -> R<Experiment> {
        let exp = exp.clone().with_seed(seed);
        match (&cell.x0, &self.grid.x0_box) {
            (None, Some(b)) => {
                exp.with_x0(&sample_box(b, seed)).map_err(|e| invalid("grid.x0_box", e.to_string()))
            }
            _ => Ok(exp),
        }
    }

    /// Validates the scenario of a cell (for `x0_box`, with every corner of
    /// the box as x0: S is convex, so the box lies in S when its corners do),
    /// naming the grid field whose value makes it invalid.
    fn check_cell(&self, cell: &Cell, eps_field: &str) -> R<Experiment> {
        let mut trials = vec![self.scenario(cell, None)];
        if let (None, Some(b)) = (&cell.x0, &self.grid.x0_box) {
            let n = b.lo.len().min(16);
            trials = (0..1usize << n)
                .map(|mask| {
                    let mut s = trials[0].clone();
                    s.x0 = (0..b.lo.len())
                        .map(|i| if i < n && mask >> i & 1 == 1 { b.hi[i] } else { b.lo[i] })
                        .collect();
                    s
                })
                .collect();
        }
        let mut first = None;
        for s in trials {
            match s.prepare() {
                Ok(exp) => {
                    first.get_or_insert(exp);
                }
                Err(err) => return Err(cell_error(cell, eps_field, &s, &err)),
            }
        }
        first.ok_or_else(|| invalid("grid", "has no cell"))
    }

    /// The scenario of a cell and seed (`None`: the base seed), with x0 drawn
    /// from the box for that seed when the grid has `x0_box`.
    pub fn scenario(&self, cell: &Cell, seed: Option<u64>) -> Scenario {
        let mut s = self.base.clone();
        s.alpha = cell.alpha;
        for (i, m) in s.modes.iter_mut().enumerate() {
            // A vector ε (a box) keeps the ratios of its radii.
            m.eps.set_scale(cell.eps[i]);
            m.delay = cell.delay[i];
        }
        s.horizon = cell.horizon;
        s.initial_mode = cell.initial_mode;
        if let Some(k) = self.steps {
            s.steps = k;
        }
        s.estimator = cell.estimator.clone();
        let seed = seed.unwrap_or(s.seed);
        s.seed = seed;
        s.x0 = match (&cell.x0, &self.grid.x0_box) {
            (Some(x), _) => x.clone(),
            (None, Some(b)) => sample_box(b, seed),
            (None, None) => s.x0,
        };
        s
    }
}

/// The error of a cell whose scenario `s` is invalid, moved from the
/// scenario's field to the grid field whose value makes it so.
fn cell_error(
    cell: &Cell,
    eps_field: &str,
    s: &Scenario,
    err: &sim::ScenarioError,
) -> CampaignError {
    let [ia, ie, id, ih, _, ix, im] = cell.at;
    let field = match err.field().map(|f| f.to_string()) {
        Some(f) if f.contains("eps") => format!("{eps_field}[{ie}]"),
        Some(f) if f.contains("delay") => format!("grid.delay[{id}]"),
        Some(f) if f == "horizon" => format!("grid.horizon[{ih}]"),
        Some(f) if f == "alpha" => format!("grid.alpha[{ia}]"),
        Some(f) if f == "x0" && cell.x0.is_none() => "grid.x0_box".into(),
        Some(f) if f == "x0" => format!("grid.x0[{ix}]"),
        Some(f) if f == "steps" => "steps".into(),
        Some(f) if f == "initial_mode" => format!("grid.initial_mode[{im}]"),
        _ => "grid".into(),
    };
    let reason = err.reason().map_or_else(|| err.to_string(), |r| r.to_string());
    let reason = if field == "grid.x0_box" {
        format!("a corner of the box {:?}: {reason}", s.x0)
    } else {
        reason
    };
    invalid(field, reason)
}
