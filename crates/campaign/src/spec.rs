//! Campaign files: the grid of a campaign and the controllers it compares, in TOML.
//!
//! This module owns the campaign format, its validation into a typed
//! [`CampaignError`] that names the file, the field path and the reason
//! (as the scenario format does, see [`sim::scenario`]), and its expansion
//! into concrete scenarios ([`Campaign::cells`]). Unknown keys are rejected.
//!
//! ```toml
//! name = "alpha-eps"
//! scenario = "paper-scaled-cost"   # a built-in name or a file (relative to this one)
//! steps = 400                      # optional: override the scenario's run length
//!
//! [grid]
//! alpha = [0.0, 100.0]             # α (default: the scenario's)
//! eps_scale = [0.5, 1.0, 2.0]      # one factor on every mode's ε ...
//! # eps = [[0.001, 0.005, 0.01]]   # ... or each mode's ε, one list per value
//! # delay = [[0.01, 0.005, 0.0025]]  # each mode's δ, one list per value
//! # horizon = [50]
//! estimator = ["uniform", "vertex"]  # "uniform", "vertex", "zero"
//! seeds = 50                       # seeds seed_start, …, seed_start + 49
//! seed_start = 1
//! # initial_mode = [1, 3]          # Algorithm 1's initial mode (1-based)
//! # x0 = [[30.0, 30.0, 0.0, 0.0]]  # a list of initial states ...
//! # [grid.x0_box]                  # ... or one x0 per seed, uniform in a box
//! # lo = [25.0, 25.0, 0.0, 0.0]
//! # hi = [35.0, 35.0, 0.0, 0.0]
//! # seed = 7
//!
//! [controllers]
//! rules = ["paper", "interval", "hysteresis:0.02"]   # Algorithm 1 with each rule
//! fixed = [1, 2, 3]                # fixed-mode baselines, 1-based (default: every mode)
//!
//! [figures]
//! x = "alpha"                      # the two grid axes of the phase diagram
//! y = "eps_scale"
//! ```

use std::collections::BTreeMap;
use std::fmt;
use std::path::{Path, PathBuf};

use anytime::SelectionRule;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use sim::scenario::{EstimatorSpec, Scenario, ScenarioError};

/// A campaign as written in its file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CampaignSpec {
    /// Short identifier, used in outputs.
    pub name: String,
    /// Free text.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub description: String,
    /// The base scenario: a built-in name or a TOML file, relative to the
    /// campaign file's folder.
    pub scenario: String,
    /// Override of the scenario's number of steps.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub steps: Option<usize>,
    /// The grid.
    #[serde(default)]
    pub grid: GridSpec,
    /// The controllers.
    #[serde(default)]
    pub controllers: ControllersSpec,
    /// The figures.
    #[serde(default)]
    pub figures: FiguresSpec,
}

/// The grid axes; an absent axis has the base scenario's one value.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GridSpec {
    /// Values of α.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub alpha: Option<Vec<f64>>,
    /// Factors on every mode's ε (exclusive with `eps`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub eps_scale: Option<Vec<f64>>,
    /// Per value, each mode's ε (exclusive with `eps_scale`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub eps: Option<Vec<Vec<f64>>>,
    /// Per value, each mode's δ.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub delay: Option<Vec<Vec<f64>>>,
    /// Values of the horizon N.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub horizon: Option<Vec<usize>>,
    /// Estimator models: `uniform`, `vertex`, `zero`.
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

/// The controllers compared in every run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllersSpec {
    /// Algorithm 1 once per selection rule (`paper`, `interval`,
    /// `hysteresis:<margin>`).
    #[serde(default = "default_rules")]
    pub rules: Vec<String>,
    /// The fixed-mode baselines (1-based; default: every mode).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fixed: Option<Vec<usize>>,
}

fn default_rules() -> Vec<String> {
    vec!["paper".into()]
}

impl Default for ControllersSpec {
    fn default() -> Self {
        ControllersSpec { rules: default_rules(), fixed: None }
    }
}

/// The axes of the phase diagram.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FiguresSpec {
    /// Horizontal axis (default: the first axis with several values).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub x: Option<String>,
    /// Vertical axis (default: the next one).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub y: Option<String>,
}

/// An invalid campaign, or a failure to run it.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CampaignError {
    /// A file could not be read.
    #[error("{}: cannot read", file.display())]
    Io {
        /// The file.
        file: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The TOML is malformed, has an unknown key, a missing key or a value
    /// of the wrong type (the parser's message names the key and the line).
    #[error("{}: {error}", file.as_deref().map_or_else(|| "<campaign>".into(), |f| f.display().to_string()))]
    Parse {
        /// The file, if any.
        file: Option<PathBuf>,
        /// The parser's error.
        error: Box<toml::de::Error>,
    },
    /// A field has an invalid value.
    #[error("{}: field `{field}`: {reason}", file.as_deref().map_or_else(|| "<campaign>".into(), |f| f.display().to_string()))]
    Invalid {
        /// The file, if any.
        file: Option<PathBuf>,
        /// Where in the campaign, e.g. `grid.eps_scale[2]`.
        field: String,
        /// Why.
        reason: String,
    },
    /// The base scenario is invalid (the error names its file and field).
    #[error("base scenario")]
    Scenario(#[source] ScenarioError),
    /// The offline tables or a run failed.
    #[error("grid cell {cell}")]
    Sim {
        /// The cell (0-based).
        cell: usize,
        /// The failure.
        #[source]
        source: sim::Error,
    },
    /// An output file could not be read or written.
    #[error("{}: {what}", path.display())]
    Output {
        /// The file.
        path: PathBuf,
        /// What failed.
        what: String,
    },
    /// Shards that cannot be merged, or an output folder of another campaign.
    #[error("{0}")]
    Mismatch(String),
}

type R<T> = Result<T, CampaignError>;

fn invalid(field: impl fmt::Display, reason: impl fmt::Display) -> CampaignError {
    CampaignError::Invalid { file: None, field: field.to_string(), reason: reason.to_string() }
}

/// A validated campaign: its spec, the base scenario and the parsed rules.
#[derive(Debug, Clone)]
pub struct Campaign {
    /// The spec as written.
    pub spec: CampaignSpec,
    /// The base scenario.
    pub base: Scenario,
    /// The selection rules of Algorithm 1.
    pub rules: Vec<SelectionRule>,
    /// The fixed-mode baselines (0-based).
    pub fixed: Vec<usize>,
    /// The grid axes with several values, in grid order, and the figure axes.
    pub figure_axes: (Option<Axis>, Option<Axis>),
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

    fn parse(s: &str) -> Option<Axis> {
        match s {
            "alpha" => Some(Axis::Alpha),
            "eps" | "eps_scale" => Some(Axis::Eps),
            "delay" => Some(Axis::Delay),
            "horizon" => Some(Axis::Horizon),
            "estimator" => Some(Axis::Estimator),
            "x0" => Some(Axis::X0),
            "initial_mode" => Some(Axis::InitialMode),
            _ => None,
        }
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
    /// `uniform`, `vertex` or `zero`.
    pub estimator: String,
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
            Axis::Estimator => self.estimator.clone(),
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

impl Campaign {
    /// Parses and validates a campaign from TOML text; a relative scenario
    /// path is resolved against `dir`.
    ///
    /// # Errors
    /// [`CampaignError::Parse`], [`CampaignError::Invalid`] naming the field,
    /// [`CampaignError::Scenario`] for the base scenario.
    pub fn from_toml_str(text: &str, dir: Option<&Path>) -> R<Campaign> {
        let spec: CampaignSpec = toml::from_str(text)
            .map_err(|e| CampaignError::Parse { file: None, error: Box::new(e) })?;
        Campaign::from_spec(spec, dir)
    }

    /// Reads, parses and validates a campaign file; every error names the file.
    ///
    /// # Errors
    /// As [`Campaign::from_toml_str`], plus [`CampaignError::Io`].
    pub fn from_toml_file(path: impl AsRef<Path>) -> R<Campaign> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path)
            .map_err(|source| CampaignError::Io { file: path.to_path_buf(), source })?;
        let with_file = |e: CampaignError| match e {
            CampaignError::Parse { error, .. } => {
                CampaignError::Parse { file: Some(path.to_path_buf()), error }
            }
            CampaignError::Invalid { field, reason, .. } => {
                CampaignError::Invalid { file: Some(path.to_path_buf()), field, reason }
            }
            e => e,
        };
        let spec: CampaignSpec = toml::from_str(&text).map_err(|e| CampaignError::Parse {
            file: Some(path.to_path_buf()),
            error: Box::new(e),
        })?;
        Campaign::from_spec(spec, path.parent()).map_err(with_file)
    }

    /// Validates a spec.
    ///
    /// # Errors
    /// As [`Campaign::from_toml_str`].
    pub fn from_spec(spec: CampaignSpec, dir: Option<&Path>) -> R<Campaign> {
        if spec.name.trim().is_empty() {
            return Err(invalid("name", "must not be empty"));
        }
        let base = load_base(&spec.scenario, dir).map_err(CampaignError::Scenario)?;
        Campaign::with_base(spec, base)
    }

    /// Validates a spec against a base scenario given directly (as read back
    /// from an output folder's `campaign.json`).
    ///
    /// # Errors
    /// As [`Campaign::from_toml_str`].
    pub fn with_base(spec: CampaignSpec, base: Scenario) -> R<Campaign> {
        if spec.name.trim().is_empty() {
            return Err(invalid("name", "must not be empty"));
        }
        base.validate().map_err(CampaignError::Scenario)?;
        let modes = base.modes.len();
        let g = &spec.grid;
        if let Some(0) = spec.steps {
            return Err(invalid("steps", "must be at least 1"));
        }
        let nonempty = |name: &str, len: Option<usize>| match len {
            Some(0) => Err(invalid(format!("grid.{name}"), "must not be empty")),
            _ => Ok(()),
        };
        nonempty("alpha", g.alpha.as_ref().map(Vec::len))?;
        nonempty("eps_scale", g.eps_scale.as_ref().map(Vec::len))?;
        nonempty("eps", g.eps.as_ref().map(Vec::len))?;
        nonempty("delay", g.delay.as_ref().map(Vec::len))?;
        nonempty("horizon", g.horizon.as_ref().map(Vec::len))?;
        nonempty("estimator", g.estimator.as_ref().map(Vec::len))?;
        nonempty("x0", g.x0.as_ref().map(Vec::len))?;
        nonempty("initial_mode", g.initial_mode.as_ref().map(Vec::len))?;
        for (i, a) in g.alpha.iter().flatten().enumerate() {
            if !(a.is_finite() && *a >= 0.0) {
                return Err(invalid(
                    format!("grid.alpha[{i}]"),
                    format!("{a} must be finite and ≥ 0"),
                ));
            }
        }
        if g.eps_scale.is_some() && g.eps.is_some() {
            return Err(invalid("grid.eps", "give `eps_scale` or `eps`, not both"));
        }
        for (i, a) in g.eps_scale.iter().flatten().enumerate() {
            if !(a.is_finite() && *a >= 0.0) {
                return Err(invalid(
                    format!("grid.eps_scale[{i}]"),
                    format!("{a} must be finite and ≥ 0"),
                ));
            }
        }
        for (name, lists) in [("eps", &g.eps), ("delay", &g.delay)] {
            for (i, v) in lists.iter().flatten().enumerate() {
                if v.len() != modes {
                    return Err(invalid(
                        format!("grid.{name}[{i}]"),
                        format!("expected {modes} entries (one per mode), found {}", v.len()),
                    ));
                }
            }
        }
        for (i, e) in g.estimator.iter().flatten().enumerate() {
            if estimator_spec(e).is_none() {
                return Err(invalid(
                    format!("grid.estimator[{i}]"),
                    format!("unknown estimator `{e}` (known: uniform, vertex, zero)"),
                ));
            }
        }
        if g.seeds == 0 {
            return Err(invalid("grid.seeds", "must be at least 1"));
        }
        if g.x0.is_some() && g.x0_box.is_some() {
            return Err(invalid("grid.x0_box", "give `x0` or `x0_box`, not both"));
        }
        let n = base.n();
        if let Some(b) = &g.x0_box {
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
        }
        let mut rules = Vec::new();
        if spec.controllers.rules.is_empty() {
            return Err(invalid("controllers.rules", "must not be empty"));
        }
        for (i, r) in spec.controllers.rules.iter().enumerate() {
            let rule: SelectionRule =
                r.parse().map_err(|e| invalid(format!("controllers.rules[{i}]"), e))?;
            if rules.contains(&rule) {
                return Err(invalid(
                    format!("controllers.rules[{i}]"),
                    format!("`{r}` is listed twice"),
                ));
            }
            rules.push(rule);
        }
        let fixed = match &spec.controllers.fixed {
            None => (0..modes).collect(),
            Some(v) => {
                let mut out = Vec::new();
                for (i, &m) in v.iter().enumerate() {
                    if m < 1 || m > modes {
                        return Err(invalid(
                            format!("controllers.fixed[{i}]"),
                            format!("{m} is outside 1..={modes}"),
                        ));
                    }
                    if out.contains(&(m - 1)) {
                        return Err(invalid(
                            format!("controllers.fixed[{i}]"),
                            format!("mode {m} is listed twice"),
                        ));
                    }
                    out.push(m - 1);
                }
                out
            }
        };
        let mut c = Campaign { spec, base, rules, fixed, figure_axes: (None, None) };
        // Every cell's scenario must validate; the error names the grid field.
        let cells = c.cells()?;
        let varying: Vec<Axis> = Axis::ALL.iter().copied().filter(|&a| c.axis_len(a) > 1).collect();
        let pick = |field: &str, v: &Option<String>| -> R<Option<Axis>> {
            match v {
                None => Ok(None),
                Some(s) => Axis::parse(s).map(Some).ok_or_else(|| {
                    invalid(
                        format!("figures.{field}"),
                        format!(
                            "unknown axis `{s}` (known: alpha, eps_scale, delay, horizon, estimator, x0, initial_mode)"
                        ),
                    )
                }),
            }
        };
        let fx = pick("x", &c.spec.figures.x)?.or_else(|| varying.first().copied());
        let fy = pick("y", &c.spec.figures.y)?
            .or_else(|| varying.iter().copied().find(|a| Some(*a) != fx));
        c.figure_axes = (fx, fy);
        if cells.is_empty() {
            return Err(invalid("grid", "has no cell"));
        }
        Ok(c)
    }

    /// Number of values of an axis.
    pub fn axis_len(&self, a: Axis) -> usize {
        let g = &self.spec.grid;
        match a {
            Axis::Alpha => g.alpha.as_ref().map_or(1, Vec::len),
            Axis::Eps => {
                g.eps_scale.as_ref().map(Vec::len).or(g.eps.as_ref().map(Vec::len)).unwrap_or(1)
            }
            Axis::Delay => g.delay.as_ref().map_or(1, Vec::len),
            Axis::Horizon => g.horizon.as_ref().map_or(1, Vec::len),
            Axis::Estimator => g.estimator.as_ref().map_or(1, Vec::len),
            Axis::X0 => g.x0.as_ref().map_or(1, Vec::len),
            Axis::InitialMode => g.initial_mode.as_ref().map_or(1, Vec::len),
        }
    }

    /// The seeds of every cell.
    pub fn seeds(&self) -> Vec<u64> {
        let start = self.spec.grid.seed_start.unwrap_or(self.base.seed);
        (0..self.spec.grid.seeds as u64).map(|i| start.wrapping_add(i)).collect()
    }

    /// Every grid cell, in grid order (α slowest, x0 fastest), each scenario
    /// validated.
    ///
    /// # Errors
    /// [`CampaignError::Invalid`] naming the grid field whose value makes the
    /// scenario invalid, with the scenario's reason.
    pub fn cells(&self) -> R<Vec<Cell>> {
        let g = &self.spec.grid;
        let base = &self.base;
        let alphas = g.alpha.clone().unwrap_or_else(|| vec![base.alpha]);
        let base_eps: Vec<f64> = base.modes.iter().map(|m| m.eps).collect();
        let (eps_field, eps): (&str, Vec<(f64, Vec<f64>)>) = match (&g.eps_scale, &g.eps) {
            (Some(sc), _) => (
                "grid.eps_scale",
                sc.iter().map(|&s| (s, base_eps.iter().map(|e| e * s).collect())).collect(),
            ),
            (None, Some(l)) => ("grid.eps", l.iter().map(|v| (1.0, v.clone())).collect()),
            (None, None) => ("grid.eps_scale", vec![(1.0, base_eps)]),
        };
        let delays =
            g.delay.clone().unwrap_or_else(|| vec![base.modes.iter().map(|m| m.delay).collect()]);
        let horizons = g.horizon.clone().unwrap_or_else(|| vec![base.horizon]);
        let ests = g.estimator.clone().unwrap_or_else(|| vec![estimator_name(&base.estimator)]);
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
                        for (is, est) in ests.iter().enumerate() {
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
                                    self.check_cell(&cell, eps_field)?;
                                    cells.push(cell);
                                }
                            }
                        }
                    }
                }
            }
        }
        Ok(cells)
    }

    /// Validates the scenario of a cell (for `x0_box`, with every corner of
    /// the box as x0: S is convex, so the box lies in S when its corners do),
    /// naming the grid field whose value makes it invalid.
    fn check_cell(&self, cell: &Cell, eps_field: &str) -> R<()> {
        let [ia, ie, id, ih, _, ix, im] = cell.at;
        let mut trials = vec![self.scenario(cell, None)];
        if let (None, Some(b)) = (&cell.x0, &self.spec.grid.x0_box) {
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
        for s in trials {
            if let Err(err) = s.validate() {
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
                return Err(invalid(field, reason));
            }
        }
        Ok(())
    }

    /// The scenario of a cell and seed (`None`: the base seed), with x0 drawn
    /// from the box for that seed when the grid has `x0_box`.
    pub fn scenario(&self, cell: &Cell, seed: Option<u64>) -> Scenario {
        let mut s = self.base.clone();
        s.alpha = cell.alpha;
        for (i, m) in s.modes.iter_mut().enumerate() {
            m.eps = cell.eps[i];
            m.delay = cell.delay[i];
        }
        s.horizon = cell.horizon;
        s.initial_mode = cell.initial_mode;
        if let Some(k) = self.spec.steps {
            s.steps = k;
        }
        if self.spec.grid.estimator.is_some() {
            s.estimator = estimator_spec(&cell.estimator).unwrap_or(EstimatorSpec::Uniform {});
        }
        let seed = seed.unwrap_or(s.seed);
        s.seed = seed;
        s.x0 = match (&cell.x0, &self.spec.grid.x0_box) {
            (Some(x), _) => x.clone(),
            (None, Some(b)) => sample_box(b, seed),
            (None, None) => s.x0,
        };
        s
    }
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

fn estimator_spec(name: &str) -> Option<EstimatorSpec> {
    match name {
        "uniform" => Some(EstimatorSpec::Uniform {}),
        "vertex" => Some(EstimatorSpec::Vertex {}),
        "zero" => Some(EstimatorSpec::Zero {}),
        _ => None,
    }
}

fn estimator_name(e: &EstimatorSpec) -> String {
    match e {
        EstimatorSpec::Vertex {} => "vertex",
        EstimatorSpec::Zero {} => "zero",
        EstimatorSpec::Replay { .. } => "replay",
        _ => "uniform",
    }
    .into()
}

fn load_base(arg: &str, dir: Option<&Path>) -> Result<Scenario, ScenarioError> {
    if sim::scenario::BUILTIN_NAMES.contains(&arg) {
        return Scenario::builtin(arg);
    }
    let p = Path::new(arg);
    let p = match dir {
        Some(d) if p.is_relative() => d.join(p),
        _ => p.to_path_buf(),
    };
    if p.exists() || arg.contains('/') || arg.ends_with(".toml") {
        return Scenario::from_toml_file(&p);
    }
    Err(ScenarioError::UnknownBuiltin { name: arg.to_owned() })
}
