//! Campaign files: the grid of a campaign and the controllers it compares, in TOML.
//!
//! This module owns the campaign format ([`CampaignSpec`]: the base
//! scenario, the controllers, the figures; the `[grid]` table is
//! [`crate::grid`]'s, [`GridSpec`]) and its validation into a [`Campaign`],
//! with errors ([`CampaignError`]) that name the file, the field path and
//! the reason (as the scenario format does, see [`sim::scenario`]). Unknown
//! keys are rejected. The expansion of the grid into cells and their
//! scenarios is [`crate::grid`]'s; [`Campaign`]'s methods give it.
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

use std::path::Path;

use anytime::SelectionRule;
use serde::{Deserialize, Serialize};
use sim::Experiment;
use sim::scenario::{EstimatorSpec, Scenario};

use crate::error::{CampaignError, R, invalid};
use crate::grid::Expansion;
use crate::grid::{Axis, Cell, GridSpec};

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

/// The controllers compared in every run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllersSpec {
    /// Algorithm 1 once per selection rule (`paper`, `interval`, `value`,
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

impl ControllersSpec {
    /// The selection rules, parsed, none twice.
    fn parse_rules(&self) -> R<Vec<SelectionRule>> {
        if self.rules.is_empty() {
            return Err(invalid("controllers.rules", "must not be empty"));
        }
        let mut rules = Vec::new();
        for (i, r) in self.rules.iter().enumerate() {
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
        Ok(rules)
    }

    /// The fixed modes (0-based) of `modes` modes, none twice (default:
    /// every mode).
    fn parse_fixed(&self, modes: usize) -> R<Vec<usize>> {
        let Some(v) = &self.fixed else { return Ok((0..modes).collect()) };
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
        Ok(out)
    }
}

impl FiguresSpec {
    /// The axes of the phase diagram: those given, else the first two of
    /// `varying` (the axes with several values, in grid order).
    fn axes(&self, varying: &[Axis]) -> R<(Option<Axis>, Option<Axis>)> {
        let pick = |field: &str, v: &Option<String>| -> R<Option<Axis>> {
            let Some(s) = v else { return Ok(None) };
            Axis::parse(s).map(Some).ok_or_else(|| {
                let known: Vec<&str> = Axis::ALL.iter().map(|a| a.name()).collect();
                invalid(
                    format!("figures.{field}"),
                    format!("unknown axis `{s}` (known: {})", known.join(", ")),
                )
            })
        };
        let fx = pick("x", &self.x)?.or_else(|| varying.first().copied());
        let fy = pick("y", &self.y)?.or_else(|| varying.iter().copied().find(|a| Some(*a) != fx));
        Ok((fx, fy))
    }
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
    /// The values of the estimator axis, parsed once from `grid.estimator`
    /// (the base scenario's model when the grid has no estimator axis).
    pub estimators: Vec<EstimatorSpec>,
    /// The grid axes with several values, in grid order, and the figure axes.
    pub figure_axes: (Option<Axis>, Option<Axis>),
    /// Per cell, its scenario prepared (validated once).
    pub(crate) experiments: Vec<Experiment>,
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
        let base = Scenario::resolve(&spec.scenario, dir).map_err(CampaignError::Scenario)?;
        // An invalid base scenario file is named in its errors.
        let file = (!sim::scenario::BUILTIN_NAMES.contains(&spec.scenario.as_str())).then(|| {
            let p = Path::new(&spec.scenario);
            match dir {
                Some(d) if p.is_relative() => d.join(p),
                _ => p.to_path_buf(),
            }
        });
        Campaign::with_base(spec, base).map_err(|e| match (e, &file) {
            (CampaignError::Scenario(se), Some(f)) => CampaignError::Scenario(se.with_file(f)),
            (e, _) => e,
        })
    }

    /// Validates a spec against a base scenario given directly (as read back
    /// from an output folder's `campaign.json`): the base scenario, the grid
    /// ([`GridSpec`]), the controllers, every cell's scenario (the error
    /// names the grid field) and the figure axes.
    ///
    /// # Errors
    /// As [`Campaign::from_toml_str`].
    pub fn with_base(spec: CampaignSpec, base: Scenario) -> R<Campaign> {
        if spec.name.trim().is_empty() {
            return Err(invalid("name", "must not be empty"));
        }
        base.prepare().map_err(CampaignError::Scenario)?;
        if let Some(0) = spec.steps {
            return Err(invalid("steps", "must be at least 1"));
        }
        let estimators = spec.grid.validate(&base)?;
        let rules = spec.controllers.parse_rules()?;
        let fixed = spec.controllers.parse_fixed(base.modes.len())?;
        let mut c = Campaign {
            spec,
            base,
            rules,
            fixed,
            estimators,
            figure_axes: (None, None),
            experiments: Vec::new(),
        };
        // Every cell's scenario must validate; the error names the grid field.
        c.experiments = c.expansion().prepare_cells()?;
        let varying: Vec<Axis> = Axis::ALL.iter().copied().filter(|&a| c.axis_len(a) > 1).collect();
        c.figure_axes = c.spec.figures.axes(&varying)?;
        if c.experiments.is_empty() {
            return Err(invalid("grid", "has no cell"));
        }
        Ok(c)
    }

    /// The grid as its expansion reads it.
    fn expansion(&self) -> Expansion<'_> {
        Expansion {
            grid: &self.spec.grid,
            base: &self.base,
            steps: self.spec.steps,
            estimators: &self.estimators,
        }
    }

    /// Number of values of an axis.
    pub fn axis_len(&self, a: Axis) -> usize {
        self.spec.grid.axis_len(a)
    }

    /// The seeds of every cell.
    pub fn seeds(&self) -> Vec<u64> {
        let start = self.spec.grid.seed_start.unwrap_or(self.base.seed);
        (0..self.spec.grid.seeds as u64).map(|i| start.wrapping_add(i)).collect()
    }

    /// Every grid cell, in grid order (α slowest, x0 fastest). Their
    /// scenarios were validated when the campaign was ([`Campaign::experiment`]).
    pub fn cells(&self) -> Vec<Cell> {
        self.expansion().cells()
    }

    /// The prepared scenario of a cell and seed, with x0 drawn from the box
    /// for that seed when the grid has `x0_box` (a point of the box, which
    /// lies in S: only its membership is checked).
    ///
    /// # Errors
    /// [`CampaignError::Invalid`] on `grid.x0_box` (never for a validated
    /// campaign), or on `grid` for a cell that is not the campaign's.
    pub fn experiment(&self, cell: &Cell, seed: u64) -> R<Experiment> {
        let exp = self
            .experiments
            .get(cell.index)
            .ok_or_else(|| invalid("grid", format!("has no cell {}", cell.index)))?;
        self.expansion().experiment(exp, cell, seed)
    }

    /// The scenario of a cell and seed (`None`: the base seed), with x0 drawn
    /// from the box for that seed when the grid has `x0_box`.
    pub fn scenario(&self, cell: &Cell, seed: Option<u64>) -> Scenario {
        self.expansion().scenario(cell, seed)
    }
}

#[cfg(test)]
mod tests;
