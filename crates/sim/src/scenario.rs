//! Scenario files: everything a closed-loop run needs, in TOML.
//!
//! This module owns the scenario format, its validation at the boundary
//! into a typed [`ScenarioError`] that names the file, the field path and the
//! reason, and the built-in scenarios `paper`, `paper-scaled` and
//! `paper-scaled-cost` of the case study (paper Section VII, with the values
//! the paper leaves open fixed by the project's case-study page).
//!
//! A scenario describes the continuous plant $\dot x = A_c x + B_c u$
//! sampled with period $T$ (discretized with delay by paper eq. 2), the
//! estimator modes $(\delta_i, \varepsilon_i, \pi_i)$, the error norm of
//! $\mathcal E(\varepsilon)$, the disturbance set $\mathcal W$, the safe set
//! $\mathcal S$ and the input set $\mathcal U$ (so $\mathcal Z = \mathcal S
//! \times \mathcal U$), the stage cost $x^\top Q x + u^\top R u$, the
//! candidate feedback (LQR weights on the expanded state of eq. 8 or an
//! explicit gain), the horizon $N$, the run length, the initial condition
//! $(x_0, u_{-1}, \text{initial mode})$, the weight $\alpha$ of Algorithm 1,
//! the random seed and the estimator model.
//!
//! Mode numbers (`initial_mode`, `fixed-mode-<i>`) are 1-based as in the
//! paper; field paths (`modes[2].delay`) use 0-based array indices.

use std::fmt;
use std::path::{Path, PathBuf};

use faer::{Col, Mat, Side};
use polytope::{Norm, Polytope, Tol};
use serde::{Deserialize, Serialize};

use crate::faults::FaultsSpec;

/// A complete closed-loop experiment.
///
/// Every field is checked by [`Scenario::validate`]; [`Scenario::from_toml_str`]
/// and [`Scenario::from_toml_file`] call it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Short identifier, used in outputs.
    pub name: String,
    /// Free text.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub description: String,
    /// Norm of the estimation error set $\mathcal E(\varepsilon) = \{e :
    /// \|e\| \le \varepsilon\}$: `"inf"`, `"1"` or `"2"`.
    pub error_norm: ErrorNorm,
    /// Weight $\alpha \ge 0$ of the estimation cost in Algorithm 1, line 7.
    pub alpha: f64,
    /// Mode in force at step 0 (1-based, as in the paper).
    pub initial_mode: usize,
    /// Prediction horizon $N \ge 1$.
    pub horizon: usize,
    /// Number of closed-loop steps.
    pub steps: usize,
    /// Initial true state $x_0$ (must lie in $\mathcal S$).
    pub x0: Vec<f64>,
    /// Input applied before step 0, $u_{-1}$ (must lie in $\mathcal U$).
    pub u_prev: Vec<f64>,
    /// Seed of every random draw of the run (estimation errors, disturbances).
    pub seed: u64,
    /// The plant.
    pub plant: PlantSpec,
    /// Estimator modes $\Delta = \{(\delta_i, \varepsilon_i, \pi_i)\}$.
    pub modes: Vec<ModeSpec>,
    /// Process-noise set $\mathcal W$ bounding $w_k$ of eq. (2).
    #[serde(default)]
    pub disturbance: DisturbanceSpec,
    /// $\mathcal S$ and $\mathcal U$.
    pub constraints: ConstraintsSpec,
    /// Stage cost weights.
    pub cost: CostSpec,
    /// Candidate feedback $K(\delta)$ of eq. (11).
    pub feedback: FeedbackSpec,
    /// How the simulated estimator draws its errors.
    #[serde(default)]
    pub estimator: EstimatorSpec,
    /// Terminal-set computation.
    #[serde(default)]
    pub terminal: TerminalSpec,
    /// Estimator and solver faults injected into the closed loop (none by
    /// default; see [`crate::faults`]).
    #[serde(default, skip_serializing_if = "FaultsSpec::is_empty")]
    pub faults: FaultsSpec,
}

/// The continuous-time plant and its sampling period.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlantSpec {
    /// $A_c$, `n × n`, row-major.
    pub a: Vec<Vec<f64>>,
    /// $B_c$, `n × m`, row-major.
    pub b: Vec<Vec<f64>>,
    /// Sampling period $T > 0$ in seconds.
    pub period: f64,
}

/// One estimator mode.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModeSpec {
    /// Worst-case delay $\delta \in [0, T]$ (seconds).
    pub delay: f64,
    /// Error bound $\varepsilon \ge 0$.
    pub eps: f64,
    /// Estimation cost $\pi(\delta) \ge 0$ per step (default 0).
    #[serde(default)]
    pub penalty: f64,
}

/// The norm of $\mathcal E(\varepsilon)$.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum ErrorNorm {
    /// $\|\cdot\|_\infty$.
    #[serde(rename = "inf")]
    Inf,
    /// $\|\cdot\|_1$.
    #[serde(rename = "1")]
    One,
    /// $\|\cdot\|_2$.
    #[serde(rename = "2")]
    Two,
}

impl ErrorNorm {
    /// The corresponding [`Norm`].
    pub fn norm(self) -> Norm {
        match self {
            ErrorNorm::Inf => Norm::Inf,
            ErrorNorm::One => Norm::One,
            ErrorNorm::Two => Norm::Two,
        }
    }
}

/// The process-noise set $\mathcal W$.
///
/// (Variants without data are written `{}` so that unknown keys next to
/// `kind` are rejected too.)
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub enum DisturbanceSpec {
    /// $\mathcal W = \{0\}$.
    None {},
    /// $\mathcal W = [lo, hi]$ (must contain 0).
    Box {
        /// Lower corner.
        lo: Vec<f64>,
        /// Upper corner.
        hi: Vec<f64>,
    },
    /// $\mathcal W = \{w : \|w\| \le r\}$.
    Ball {
        /// Norm of the ball.
        norm: ErrorNorm,
        /// Radius $r \ge 0$.
        radius: f64,
    },
    /// Recorded process noise: $w_k$ from a CSV file (one row per step, `n`
    /// values; the same rules as the error replay), bounded by the box
    /// $\mathcal W = [lo, hi]$ that the tightening uses; every row must lie
    /// in it.
    Replay {
        /// The CSV file, relative to the scenario file's folder.
        path: PathBuf,
        /// Lower corner of $\mathcal W$.
        lo: Vec<f64>,
        /// Upper corner of $\mathcal W$.
        hi: Vec<f64>,
    },
}

/// $\mathcal S$ (on $x$) and $\mathcal U$ (on $u$).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConstraintsSpec {
    /// The safe set $\mathcal S$.
    pub state: SetSpec,
    /// The input set $\mathcal U$.
    pub input: SetSpec,
}

/// A polytope given by bounds, by inequality rows, or by both (their
/// intersection). At least one of the two forms is required.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SetSpec {
    /// Lower bounds (with `hi`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lo: Option<Vec<f64>>,
    /// Upper bounds (with `lo`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hi: Option<Vec<f64>>,
    /// Rows of $A$ in $\{v : A v \le b\}$ (with `b`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub a: Option<Vec<Vec<f64>>>,
    /// Right-hand side $b$ (with `a`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub b: Option<Vec<f64>>,
}

/// Stage cost $\ell(x, u) = x^\top Q x + u^\top R u$.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CostSpec {
    /// $Q \succeq 0$, `n × n`.
    pub q: Vec<Vec<f64>>,
    /// $R \succ 0$, `m × m`.
    pub r: Vec<Vec<f64>>,
}

/// The candidate feedback $K(\delta)$ on the expanded state $z = (x, u_{-})$.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub enum FeedbackSpec {
    /// Discrete LQR of $(\hat A(\delta), \hat B(\delta))$ (eq. 8) with weights
    /// $Q_K \succeq 0$ (`(n+m) × (n+m)`) and $R_K \succ 0$ (`m × m`).
    Lqr {
        /// $Q_K$.
        q: Vec<Vec<f64>>,
        /// $R_K$.
        r: Vec<Vec<f64>>,
    },
    /// An explicit gain $K$, `m × (n+m)`, used for every mode.
    Gain {
        /// $K$.
        k: Vec<Vec<f64>>,
    },
}

/// How the simulated estimator produces $e_k$ with $\hat x_k = x_k + e_k$.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub enum EstimatorSpec {
    /// Uniformly distributed in $\mathcal E(\varepsilon_k)$ (seeded).
    Uniform {},
    /// A random vertex of $\mathcal E(\varepsilon_k)$ (∞-norm: $\varepsilon s$
    /// with random signs $s$; 1-norm: $\pm\varepsilon e_i$; 2-norm: a random
    /// point of the sphere).
    Vertex {},
    /// $e_k = 0$.
    Zero {},
    /// Normalized errors $\tilde e_k$ from a CSV file (one row per step, `n`
    /// values, $\|\tilde e_k\| \le 1$), applied as $e_k = \varepsilon_k \tilde e_k$.
    Replay {
        /// The CSV file, relative to the scenario file's folder.
        path: PathBuf,
    },
}

/// How the terminal set $\mathcal C(\delta, \varepsilon)$ of eq. (13) is computed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TerminalSpec {
    /// The method (default `max-rci`).
    #[serde(default)]
    pub method: TerminalMethodSpec,
    /// Iteration cap of the outside-in RCI and the RPI recursions.
    #[serde(default = "TerminalSpec::default_max_iter")]
    pub max_iter: usize,
    /// Iteration cap of the inside-out growth.
    #[serde(default = "TerminalSpec::default_growth_iter")]
    pub growth_iter: usize,
}

/// Terminal-set methods.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TerminalMethodSpec {
    /// The maximal RCI set (outside-in, paper Section VI-B); when it does not
    /// converge within `max_iter`, inside-out growth from the LQR RPI set.
    #[default]
    MaxRci,
    /// The maximal RCI set, failing when it does not converge.
    MaxRciStrict,
    /// Inside-out growth from the maximal RPI set of the LQR closed loop.
    InsideOut,
    /// The maximal RPI set of the LQR closed loop.
    MaxRpiLqr,
}

impl Default for DisturbanceSpec {
    fn default() -> Self {
        DisturbanceSpec::None {}
    }
}

impl Default for EstimatorSpec {
    fn default() -> Self {
        EstimatorSpec::Uniform {}
    }
}

impl TerminalSpec {
    fn default_max_iter() -> usize {
        200
    }
    fn default_growth_iter() -> usize {
        30
    }
}

impl Default for TerminalSpec {
    fn default() -> Self {
        TerminalSpec {
            method: TerminalMethodSpec::default(),
            max_iter: Self::default_max_iter(),
            growth_iter: Self::default_growth_iter(),
        }
    }
}

/// One segment of a [`FieldPath`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Segment {
    /// A table key.
    Key(&'static str),
    /// A 0-based array index.
    Index(usize),
}

/// The path of a field inside a scenario, e.g. `modes[2].delay`.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct FieldPath(pub Vec<Segment>);

impl FieldPath {
    /// The path of a top-level key, e.g. `steps`.
    pub fn key(k: &'static str) -> Self {
        FieldPath(vec![Segment::Key(k)])
    }
    fn then(&self, k: &'static str) -> Self {
        let mut v = self.0.clone();
        v.push(Segment::Key(k));
        FieldPath(v)
    }
    fn at(&self, i: usize) -> Self {
        let mut v = self.0.clone();
        v.push(Segment::Index(i));
        FieldPath(v)
    }
}

impl fmt::Display for FieldPath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, s) in self.0.iter().enumerate() {
            match s {
                Segment::Key(k) if i == 0 => write!(f, "{k}")?,
                Segment::Key(k) => write!(f, ".{k}")?,
                Segment::Index(j) => write!(f, "[{j}]")?,
            }
        }
        Ok(())
    }
}

/// Why a field is invalid.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Reason {
    /// A vector of the wrong length.
    #[error("expected {expected} entries, found {found}")]
    Length {
        /// Expected length.
        expected: usize,
        /// Length found.
        found: usize,
    },
    /// A matrix row of the wrong length.
    #[error("row {row} has {found} entries, expected {expected}")]
    RowLength {
        /// Row index.
        row: usize,
        /// Expected length.
        expected: usize,
        /// Length found.
        found: usize,
    },
    /// A NaN or infinite number.
    #[error("entry {index} is not finite ({value})")]
    NonFinite {
        /// Flat (row-major) index of the entry.
        index: usize,
        /// The value.
        value: f64,
    },
    /// A matrix that must be symmetric is not.
    #[error("not symmetric: entry ({row}, {col}) differs from its transpose by {diff}")]
    NotSymmetric {
        /// Row.
        row: usize,
        /// Column.
        col: usize,
        /// |M_ij − M_ji|.
        diff: f64,
    },
    /// A matrix that must be positive semidefinite is not.
    #[error("not positive semidefinite: smallest eigenvalue {min_eigenvalue}")]
    NotPsd {
        /// Smallest eigenvalue.
        min_eigenvalue: f64,
    },
    /// A matrix that must be positive definite is not.
    #[error("not positive definite: smallest eigenvalue {min_eigenvalue}")]
    NotPd {
        /// Smallest eigenvalue.
        min_eigenvalue: f64,
    },
    /// A number outside its allowed interval.
    #[error("{value} is outside [{lo}, {hi}]")]
    OutOfRange {
        /// The value.
        value: f64,
        /// Lower limit.
        lo: f64,
        /// Upper limit.
        hi: f64,
    },
    /// An integer outside its allowed range.
    #[error("{value} is outside {lo}..={hi}")]
    IndexOutOfRange {
        /// The value.
        value: usize,
        /// Smallest allowed.
        lo: usize,
        /// Largest allowed.
        hi: usize,
    },
    /// A list that must not be empty is empty.
    #[error("must not be empty")]
    Empty,
    /// A set given by neither bounds nor rows, or by only half of a pair.
    #[error("give `lo` and `hi`, or `a` and `b`, or both pairs")]
    IncompleteSet,
    /// A lower bound above its upper bound.
    #[error("lower bound {lo} exceeds upper bound {hi} at index {index}")]
    InvertedBounds {
        /// Index.
        index: usize,
        /// Lower bound.
        lo: f64,
        /// Upper bound.
        hi: f64,
    },
    /// An inequality row that is all zeros.
    #[error("row {row} is zero")]
    ZeroRow {
        /// Row.
        row: usize,
    },
    /// A point outside the set it must belong to.
    #[error("not inside {set}: row {row} is violated by {violation}")]
    NotInSet {
        /// The set (`"S"`, `"U"`).
        set: &'static str,
        /// The most violated row of the set's H-representation.
        row: usize,
        /// The violation (distance, as rows are normalized).
        violation: f64,
    },
    /// A set that must be non-empty is empty (or its emptiness test failed).
    #[error("the set is empty")]
    EmptySet,
    /// A constraint set that must be bounded is not (a coordinate or a
    /// direction has no bound).
    #[error("the set is unbounded: every direction needs a bound (`lo`/`hi` or rows `a`/`b`)")]
    Unbounded,
    /// A disturbance box that does not contain the origin.
    #[error("must contain the origin")]
    NoOrigin,
    /// A zero where a positive integer is needed.
    #[error("must be at least 1")]
    Zero,
    /// A size whose memory would exceed [`MEMORY_LIMIT_BYTES`] (estimated
    /// before anything is allocated).
    #[error("{value} would need about {} MiB for {what}, above the limit of {} MiB", .bytes / (1 << 20), .limit / (1 << 20))]
    TooLarge {
        /// The value given.
        value: usize,
        /// What the memory is for.
        what: &'static str,
        /// The estimate, in bytes.
        bytes: u64,
        /// [`MEMORY_LIMIT_BYTES`].
        limit: u64,
    },
    /// A field that this table does not take.
    #[error("not allowed here: {hint}")]
    NotApplicable {
        /// What is allowed instead.
        hint: &'static str,
    },
    /// A disturbance replay row outside $\mathcal W$.
    #[error("row {row} leaves W = [lo, hi] at entry {index} ({value})")]
    OutsideW {
        /// Row (0-based, without header).
        row: usize,
        /// Entry.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// A replay file with a row whose norm exceeds 1.
    #[error("row {row} has norm {norm} > 1")]
    NormAboveOne {
        /// Row (0-based, without header).
        row: usize,
        /// Its norm.
        norm: f64,
    },
    /// A replay file that cannot be parsed.
    #[error("line {line}: not a number")]
    Unparsable {
        /// 1-based line number.
        line: usize,
    },
    /// A replay file shorter than the run.
    #[error("has {found} rows, the run needs {needed}")]
    TooShort {
        /// Rows found.
        found: usize,
        /// Rows needed.
        needed: usize,
    },
}

/// An invalid scenario.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ScenarioError {
    /// A file could not be read.
    #[error("{}: cannot read", file.display())]
    Io {
        /// The file.
        file: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The TOML is malformed, has an unknown key, a missing key or a value
    /// of the wrong type.
    // The parser's message is the whole explanation: it is part of this
    // message and not a separate `source`, so a printed chain shows it once.
    #[error("{}: {error}", file.as_deref().map_or_else(|| "<scenario>".into(), |f| f.display().to_string()))]
    Parse {
        /// The file, if any.
        file: Option<PathBuf>,
        /// The parser's error (names the key and the line).
        error: Box<toml::de::Error>,
    },
    /// A field has an invalid value.
    #[error("{}: field `{field}`: {reason}", file.as_deref().map_or_else(|| "<scenario>".into(), |f| f.display().to_string()))]
    Invalid {
        /// The file, if any.
        file: Option<PathBuf>,
        /// Where in the scenario.
        field: FieldPath,
        /// Why.
        reason: Reason,
    },
    /// No built-in scenario has this name.
    #[error("unknown built-in scenario `{name}` (known: paper, paper-scaled, paper-scaled-cost)")]
    UnknownBuiltin {
        /// The name asked for.
        name: String,
    },
}

impl ScenarioError {
    /// The field path, for [`ScenarioError::Invalid`].
    pub fn field(&self) -> Option<&FieldPath> {
        match self {
            ScenarioError::Invalid { field, .. } => Some(field),
            _ => None,
        }
    }
    /// The reason, for [`ScenarioError::Invalid`].
    pub fn reason(&self) -> Option<&Reason> {
        match self {
            ScenarioError::Invalid { reason, .. } => Some(reason),
            _ => None,
        }
    }
    /// Names `f` as the file of the error, unless it names one already
    /// (a replay file's error names the replay file).
    fn with_file(self, f: &Path) -> Self {
        match self {
            ScenarioError::Invalid { field, reason, file } => ScenarioError::Invalid {
                file: Some(file.unwrap_or_else(|| f.to_path_buf())),
                field,
                reason,
            },
            ScenarioError::Parse { error, .. } => {
                ScenarioError::Parse { file: Some(f.to_path_buf()), error }
            }
            e => e,
        }
    }
}

fn invalid(field: FieldPath, reason: Reason) -> ScenarioError {
    ScenarioError::Invalid { file: None, field, reason }
}

/// The memory the precomputed Gram matrices of a scenario's tables may
/// take (1 GiB); above it they are filled lazily online
/// ([`Scenario::gram_policy`]).
pub const GRAM_PRECOMPUTE_LIMIT_BYTES: u64 = 1 << 30;

/// The memory a scenario may ask for, for its offline tables and for its
/// trace alike, checked before anything is allocated (8 GiB, a third of the
/// 24 GiB machines this is developed on).
pub const MEMORY_LIMIT_BYTES: u64 = 8 << 30;

/// Names of the built-in scenarios.
pub const BUILTIN_NAMES: [&str; 3] = ["paper", "paper-scaled", "paper-scaled-cost"];

const PAPER_TOML: &str = include_str!("../scenarios/paper.toml");
const PAPER_SCALED_TOML: &str = include_str!("../scenarios/paper-scaled.toml");
const PAPER_SCALED_COST_TOML: &str = include_str!("../scenarios/paper-scaled-cost.toml");

type R<T> = std::result::Result<T, ScenarioError>;

impl Scenario {
    /// A built-in scenario: `paper`, `paper-scaled` or `paper-scaled-cost`,
    /// parsed from the TOML file shipped in `crates/sim/scenarios/` (embedded
    /// in the library, so it is the one source of the built-in values).
    ///
    /// # Errors
    /// [`ScenarioError::UnknownBuiltin`] for any other name.
    pub fn builtin(name: &str) -> R<Scenario> {
        let text = Scenario::builtin_toml(name)
            .ok_or_else(|| ScenarioError::UnknownBuiltin { name: name.to_owned() })?;
        Scenario::from_toml_str(text)
    }

    /// The shipped TOML text of a built-in scenario (with comments).
    pub fn builtin_toml(name: &str) -> Option<&'static str> {
        match name {
            "paper" => Some(PAPER_TOML),
            "paper-scaled" => Some(PAPER_SCALED_TOML),
            "paper-scaled-cost" => Some(PAPER_SCALED_COST_TOML),
            _ => None,
        }
    }

    /// Parses and validates a scenario from TOML text.
    ///
    /// # Errors
    /// [`ScenarioError::Parse`] for malformed TOML, unknown or missing keys;
    /// [`ScenarioError::Invalid`] for a value that fails validation.
    pub fn from_toml_str(text: &str) -> R<Scenario> {
        let s: Scenario = toml::from_str(text)
            .map_err(|e| ScenarioError::Parse { file: None, error: Box::new(e) })?;
        s.validate()?;
        Ok(s)
    }

    /// Reads, parses and validates a scenario file. A relative replay path
    /// is resolved against the file's folder.
    ///
    /// # Errors
    /// As [`Scenario::from_toml_str`], plus [`ScenarioError::Io`]; every
    /// error names the file.
    pub fn from_toml_file(path: impl AsRef<Path>) -> R<Scenario> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path)
            .map_err(|source| ScenarioError::Io { file: path.to_path_buf(), source })?;
        let mut s: Scenario = toml::from_str(&text).map_err(|e| ScenarioError::Parse {
            file: Some(path.to_path_buf()),
            error: Box::new(e),
        })?;
        if let EstimatorSpec::Replay { path: p } = &mut s.estimator
            && p.is_relative()
            && let Some(dir) = path.parent()
        {
            *p = dir.join(&*p);
        }
        if let DisturbanceSpec::Replay { path: p, .. } = &mut s.disturbance
            && p.is_relative()
            && let Some(dir) = path.parent()
        {
            *p = dir.join(&*p);
        }
        s.validate().map_err(|e| e.with_file(path))?;
        Ok(s)
    }

    /// The scenario as TOML text (without comments).
    ///
    /// # Errors
    /// Only if serialization fails, which the scenario types rule out.
    pub fn to_toml_string(&self) -> std::result::Result<String, toml::ser::Error> {
        toml::to_string(self)
    }

    /// State dimension `n`.
    pub fn n(&self) -> usize {
        self.plant.a.len()
    }

    /// Input dimension `m`.
    pub fn m(&self) -> usize {
        self.plant.b.first().map_or(0, Vec::len)
    }

    /// Index (0-based) of the initial mode.
    pub fn initial_mode_index(&self) -> usize {
        self.initial_mode.saturating_sub(1)
    }

    /// A lower estimate of the memory of the offline tables, in bytes: per
    /// (current, candidate) pair of modes the condensed Hessian
    /// ($n_v^2$ with $n_v = m(N+1)$), the constraint matrix and the scaled
    /// rows of the dual set-up (twice $r\,n_v$ with $r = (N+2)$ times the
    /// rows of $\mathcal Z$, terminal rows not counted) and the Gram
    /// matrix of the dual solver ($r^2$ when precomputed, see
    /// [`Scenario::gram_policy`]; a lazy cache, which grows with the rows
    /// that become active, is not counted), 8 bytes each.
    pub fn tables_bytes_estimate(&self) -> u64 {
        let (nv, r, pairs) = self.qp_sizes();
        // A lazy cache grows only with the rows that become active: not
        // counted in this lower estimate.
        let gram = if self.gram_policy() == mpc::GramPolicy::Precomputed {
            r.saturating_mul(r)
        } else {
            0
        };
        let per_pair = nv
            .saturating_mul(nv)
            .saturating_add(r.saturating_mul(nv).saturating_mul(2))
            .saturating_add(gram);
        let bytes = pairs.saturating_mul(8).saturating_mul(per_pair);
        u64::try_from(bytes).unwrap_or(u64::MAX)
    }

    /// $(n_v, r, \text{pairs})$ of the condensed QPs, saturating (a horizon
    /// near `usize::MAX` squares past `u128`, found by the `fuzz` harness;
    /// any saturated value is far above the limit).
    fn qp_sizes(&self) -> (u128, u128, u128) {
        let m = self.m() as u128;
        let z_rows = 2 * (self.n() + self.m()) as u128
            + self.constraints.state.a.as_ref().map_or(0, |a| a.len()) as u128
            + self.constraints.input.a.as_ref().map_or(0, |a| a.len()) as u128;
        let h = self.horizon as u128;
        let nv = m.saturating_mul(h + 1);
        let r = (h + 2).saturating_mul(z_rows);
        let pairs = (self.modes.len() as u128).saturating_pow(2);
        (nv, r, pairs)
    }

    /// How the dual solver's Gram matrices are held:
    /// [`mpc::GramPolicy::Precomputed`] (no Gram work online, so the first
    /// step is as fast as later ones) when all of them together take at
    /// most [`GRAM_PRECOMPUTE_LIMIT_BYTES`], else [`mpc::GramPolicy::Lazy`].
    pub fn gram_policy(&self) -> mpc::GramPolicy {
        let (_, r, pairs) = self.qp_sizes();
        let bytes = pairs.saturating_mul(8).saturating_mul(r.saturating_mul(r));
        if bytes <= GRAM_PRECOMPUTE_LIMIT_BYTES as u128 {
            mpc::GramPolicy::Precomputed
        } else {
            mpc::GramPolicy::Lazy
        }
    }

    /// An estimate of the memory of the closed-loop trace, in bytes: one
    /// record per step for Algorithm 1 and every baseline (states,
    /// estimates, inputs, per-mode costs and bookkeeping).
    pub fn trace_bytes_estimate(&self) -> u64 {
        let per_record = 8 * (2 * self.n() + self.m() + 2 * self.modes.len()) as u128 + 160;
        let controllers = 1 + self.modes.len() as u128;
        let bytes = (self.steps as u128).saturating_mul(controllers).saturating_mul(per_record);
        u64::try_from(bytes).unwrap_or(u64::MAX)
    }

    /// [`Reason::TooLarge`] for `horizon` or `steps` whose memory estimate
    /// exceeds [`MEMORY_LIMIT_BYTES`].
    fn check_sizes(&self) -> R<()> {
        let limit = MEMORY_LIMIT_BYTES;
        let bytes = self.tables_bytes_estimate();
        if bytes > limit {
            let what = "the offline tables (condensed QPs of every mode pair)";
            let reason = Reason::TooLarge { value: self.horizon, what, bytes, limit };
            return Err(invalid(FieldPath::key("horizon"), reason));
        }
        let bytes = self.trace_bytes_estimate();
        if bytes > limit {
            let what = "the closed-loop trace";
            let reason = Reason::TooLarge { value: self.steps, what, bytes, limit };
            return Err(invalid(FieldPath::key("steps"), reason));
        }
        Ok(())
    }

    /// Checks every field; the first problem found is returned.
    ///
    /// # Errors
    /// [`ScenarioError::Invalid`] naming the field and the reason.
    pub fn validate(&self) -> R<()> {
        let plant = FieldPath::key("plant");
        let n = self.plant.a.len();
        if n == 0 {
            return Err(invalid(plant.then("a"), Reason::Empty));
        }
        check_matrix(&plant.then("a"), &self.plant.a, n, n)?;
        if self.plant.b.len() != n {
            return Err(invalid(
                plant.then("b"),
                Reason::Length { expected: n, found: self.plant.b.len() },
            ));
        }
        let m = self.plant.b[0].len();
        if m == 0 {
            return Err(invalid(plant.then("b"), Reason::Empty));
        }
        check_matrix(&plant.then("b"), &self.plant.b, n, m)?;
        let t = self.plant.period;
        if !(t.is_finite() && t > 0.0) {
            return Err(invalid(
                plant.then("period"),
                Reason::OutOfRange { value: t, lo: f64::MIN_POSITIVE, hi: f64::INFINITY },
            ));
        }

        let modes = FieldPath::key("modes");
        if self.modes.is_empty() {
            return Err(invalid(modes, Reason::Empty));
        }
        for (i, md) in self.modes.iter().enumerate() {
            let p = modes.at(i);
            check_range(&p.then("delay"), md.delay, 0.0, t)?;
            check_range(&p.then("eps"), md.eps, 0.0, f64::INFINITY)?;
            check_range(&p.then("penalty"), md.penalty, 0.0, f64::INFINITY)?;
        }
        check_range(&FieldPath::key("alpha"), self.alpha, 0.0, f64::INFINITY)?;
        if self.initial_mode < 1 || self.initial_mode > self.modes.len() {
            return Err(invalid(
                FieldPath::key("initial_mode"),
                Reason::IndexOutOfRange { value: self.initial_mode, lo: 1, hi: self.modes.len() },
            ));
        }
        if self.horizon == 0 {
            return Err(invalid(FieldPath::key("horizon"), Reason::Zero));
        }
        if self.steps == 0 {
            return Err(invalid(FieldPath::key("steps"), Reason::Zero));
        }
        self.check_sizes()?;

        let d = FieldPath::key("disturbance");
        match &self.disturbance {
            DisturbanceSpec::None {} => {}
            DisturbanceSpec::Box { lo, hi } | DisturbanceSpec::Replay { lo, hi, .. } => {
                check_vec(&d.then("lo"), lo, n)?;
                check_vec(&d.then("hi"), hi, n)?;
                for i in 0..n {
                    if lo[i] > hi[i] {
                        return Err(invalid(
                            d.then("lo"),
                            Reason::InvertedBounds { index: i, lo: lo[i], hi: hi[i] },
                        ));
                    }
                    if lo[i] > 0.0 || hi[i] < 0.0 {
                        return Err(invalid(d.clone(), Reason::NoOrigin));
                    }
                }
            }
            DisturbanceSpec::Ball { radius, .. } => {
                check_range(&d.then("radius"), *radius, 0.0, f64::INFINITY)?;
            }
        }

        let c = FieldPath::key("constraints");
        let s = set_polytope(&c.then("state"), &self.constraints.state, n)?;
        let u = set_polytope(&c.then("input"), &self.constraints.input, m)?;

        let cost = FieldPath::key("cost");
        check_psd(&cost.then("q"), &self.cost.q, n, false)?;
        check_psd(&cost.then("r"), &self.cost.r, m, true)?;

        let fb = FieldPath::key("feedback");
        match &self.feedback {
            FeedbackSpec::Lqr { q, r } => {
                check_psd(&fb.then("q"), q, n + m, false)?;
                check_psd(&fb.then("r"), r, m, true)?;
            }
            FeedbackSpec::Gain { k } => {
                if k.len() != m {
                    return Err(invalid(
                        fb.then("k"),
                        Reason::Length { expected: m, found: k.len() },
                    ));
                }
                check_matrix(&fb.then("k"), k, m, n + m)?;
            }
        }

        check_vec(&FieldPath::key("x0"), &self.x0, n)?;
        check_vec(&FieldPath::key("u_prev"), &self.u_prev, m)?;
        check_member(&FieldPath::key("x0"), &s, &self.x0, "S")?;
        check_member(&FieldPath::key("u_prev"), &u, &self.u_prev, "U")?;

        if self.terminal.max_iter == 0 {
            return Err(invalid(FieldPath::key("terminal").then("max_iter"), Reason::Zero));
        }
        if self.terminal.growth_iter == 0 {
            return Err(invalid(FieldPath::key("terminal").then("growth_iter"), Reason::Zero));
        }
        self.validate_faults()?;
        // The replay files are read and checked here, so that `scenario
        // check` rejects what `simulate` would.
        crate::estimator::Estimator::from_scenario(self)?;
        crate::estimator::Disturbance::from_scenario(self)?;
        Ok(())
    }

    fn validate_faults(&self) -> R<()> {
        let f = FieldPath::key("faults");
        for (key, rate) in self.faults.kinds() {
            let p = f.then(key);
            check_range(&p.then("probability"), rate.probability, 0.0, 1.0)?;
            for (i, &k) in rate.steps.iter().enumerate() {
                if k >= self.steps {
                    return Err(invalid(
                        p.then("steps").at(i),
                        Reason::IndexOutOfRange { value: k, lo: 0, hi: self.steps - 1 },
                    ));
                }
            }
            match (key, rate.factor) {
                (_, None) => {}
                ("late" | "beyond_eps", Some(v)) => {
                    check_range(&p.then("factor"), v, 1.0, f64::INFINITY)?;
                    if v == 1.0 {
                        return Err(invalid(
                            p.then("factor"),
                            Reason::OutOfRange { value: v, lo: 1.0, hi: f64::INFINITY },
                        ));
                    }
                }
                (_, Some(_)) => {
                    return Err(invalid(
                        p.then("factor"),
                        Reason::NotApplicable {
                            hint: "only `late` and `beyond_eps` take a factor",
                        },
                    ));
                }
            }
        }
        Ok(())
    }

    /// The safe set $\mathcal S$ as an H-polytope.
    ///
    /// # Errors
    /// As [`Scenario::validate`] for `constraints.state`.
    pub fn state_set(&self) -> R<Polytope> {
        set_polytope(
            &FieldPath::key("constraints").then("state"),
            &self.constraints.state,
            self.n(),
        )
    }

    /// The input set $\mathcal U$ as an H-polytope.
    ///
    /// # Errors
    /// As [`Scenario::validate`] for `constraints.input`.
    pub fn input_set(&self) -> R<Polytope> {
        set_polytope(
            &FieldPath::key("constraints").then("input"),
            &self.constraints.input,
            self.m(),
        )
    }

    /// $\mathcal Z = \mathcal S \times \mathcal U$ on $z = (x, u_{k-1})$.
    ///
    /// # Errors
    /// As [`Scenario::state_set`] and [`Scenario::input_set`].
    pub fn z_set(&self) -> R<Polytope> {
        let s = self.state_set()?;
        let u = self.input_set()?;
        let (n, m) = (s.dim(), u.dim());
        let rows = s.nrows() + u.nrows();
        let mut a = Mat::<f64>::zeros(rows, n + m);
        let mut b = Col::<f64>::zeros(rows);
        for i in 0..s.nrows() {
            for j in 0..n {
                a[(i, j)] = s.a()[(i, j)];
            }
            b[i] = s.b()[i];
        }
        for i in 0..u.nrows() {
            for j in 0..m {
                a[(s.nrows() + i, n + j)] = u.a()[(i, j)];
            }
            b[s.nrows() + i] = u.b()[i];
        }
        Polytope::new(a, b).map_err(|_| invalid(FieldPath::key("constraints"), Reason::EmptySet))
    }
}

/// A row-major matrix as a faer matrix.
///
/// # Panics
/// If the rows have different lengths (validated scenarios never do).
#[track_caller]
pub fn to_mat(rows: &[Vec<f64>]) -> Mat<f64> {
    let nr = rows.len();
    let nc = rows.first().map_or(0, Vec::len);
    assert!(rows.iter().all(|r| r.len() == nc), "ragged matrix");
    Mat::from_fn(nr, nc, |i, j| rows[i][j])
}

/// A vector as a faer column.
pub fn to_col(v: &[f64]) -> Col<f64> {
    Col::from_fn(v.len(), |i| v[i])
}

fn check_range(p: &FieldPath, v: f64, lo: f64, hi: f64) -> R<()> {
    if !v.is_finite() {
        return Err(invalid(p.clone(), Reason::NonFinite { index: 0, value: v }));
    }
    if v < lo || v > hi {
        return Err(invalid(p.clone(), Reason::OutOfRange { value: v, lo, hi }));
    }
    Ok(())
}

fn check_vec(p: &FieldPath, v: &[f64], n: usize) -> R<()> {
    if v.len() != n {
        return Err(invalid(p.clone(), Reason::Length { expected: n, found: v.len() }));
    }
    if let Some((index, &value)) = v.iter().enumerate().find(|(_, x)| !x.is_finite()) {
        return Err(invalid(p.clone(), Reason::NonFinite { index, value }));
    }
    Ok(())
}

fn check_matrix(p: &FieldPath, rows: &[Vec<f64>], nr: usize, nc: usize) -> R<()> {
    if rows.len() != nr {
        return Err(invalid(p.clone(), Reason::Length { expected: nr, found: rows.len() }));
    }
    for (i, r) in rows.iter().enumerate() {
        if r.len() != nc {
            return Err(invalid(
                p.clone(),
                Reason::RowLength { row: i, expected: nc, found: r.len() },
            ));
        }
        if let Some((j, &value)) = r.iter().enumerate().find(|(_, x)| !x.is_finite()) {
            return Err(invalid(p.clone(), Reason::NonFinite { index: i * nc + j, value }));
        }
    }
    Ok(())
}

/// Symmetric, and PSD (or PD with `strict`), up to `mpc`'s tolerance of
/// weight checks ([`mpc::WEIGHT_TOL`] relative to [`mpc::weight_scale`]),
/// so that the scenario check and the library agree on every matrix.
fn check_psd(p: &FieldPath, rows: &[Vec<f64>], n: usize, strict: bool) -> R<()> {
    check_matrix(p, rows, n, n)?;
    let m = to_mat(rows);
    let tol = mpc::WEIGHT_TOL * mpc::weight_scale(m.as_ref());
    for i in 0..n {
        for j in 0..i {
            let diff = (m[(i, j)] - m[(j, i)]).abs();
            if diff > tol {
                return Err(invalid(p.clone(), Reason::NotSymmetric { row: i, col: j, diff }));
            }
        }
    }
    let ev = m
        .self_adjoint_eigenvalues(Side::Lower)
        .map_err(|_| invalid(p.clone(), Reason::NotPsd { min_eigenvalue: f64::NAN }))?;
    let min = ev.iter().copied().fold(f64::INFINITY, f64::min);
    if strict {
        if min.is_nan() || min <= tol {
            return Err(invalid(p.clone(), Reason::NotPd { min_eigenvalue: min }));
        }
    } else if min.is_nan() || min < -tol {
        return Err(invalid(p.clone(), Reason::NotPsd { min_eigenvalue: min }));
    }
    Ok(())
}

fn set_polytope(p: &FieldPath, spec: &SetSpec, n: usize) -> R<Polytope> {
    let mut rows: Vec<Vec<f64>> = Vec::new();
    let mut rhs: Vec<f64> = Vec::new();
    match (&spec.lo, &spec.hi) {
        (Some(lo), Some(hi)) => {
            check_vec(&p.then("lo"), lo, n)?;
            check_vec(&p.then("hi"), hi, n)?;
            for i in 0..n {
                if lo[i] > hi[i] {
                    return Err(invalid(
                        p.then("lo"),
                        Reason::InvertedBounds { index: i, lo: lo[i], hi: hi[i] },
                    ));
                }
                let mut e = vec![0.0; n];
                e[i] = 1.0;
                rows.push(e.clone());
                rhs.push(hi[i]);
                e[i] = -1.0;
                rows.push(e);
                rhs.push(-lo[i]);
            }
        }
        (None, None) => {}
        _ => return Err(invalid(p.clone(), Reason::IncompleteSet)),
    }
    match (&spec.a, &spec.b) {
        (Some(a), Some(b)) => {
            if a.is_empty() {
                return Err(invalid(p.then("a"), Reason::Empty));
            }
            check_matrix(&p.then("a"), a, a.len(), n)?;
            check_vec(&p.then("b"), b, a.len())?;
            for (i, r) in a.iter().enumerate() {
                if r.iter().all(|&x| x == 0.0) {
                    return Err(invalid(p.then("a"), Reason::ZeroRow { row: i }));
                }
            }
            rows.extend(a.iter().cloned());
            rhs.extend(b.iter().copied());
        }
        (None, None) => {}
        _ => return Err(invalid(p.clone(), Reason::IncompleteSet)),
    }
    if rows.is_empty() {
        return Err(invalid(p.clone(), Reason::IncompleteSet));
    }
    let poly = Polytope::new(to_mat(&rows), to_col(&rhs))
        .map_err(|_| invalid(p.clone(), Reason::EmptySet))?;
    match poly.is_empty(Tol::DEFAULT) {
        Ok(false) => {}
        _ => return Err(invalid(p.clone(), Reason::EmptySet)),
    }
    // S and U must be bounded (the tightening and the terminal set need
    // it); checked here so that `scenario check` catches what `simulate`
    // would only find offline.
    match poly.is_bounded(Tol::DEFAULT) {
        Ok(true) => Ok(poly),
        _ => Err(invalid(p.clone(), Reason::Unbounded)),
    }
}

fn check_member(p: &FieldPath, set: &Polytope, v: &[f64], name: &'static str) -> R<()> {
    let x = to_col(v);
    if set.contains(x.as_ref(), Tol::DEFAULT) {
        return Ok(());
    }
    let r = set.a() * &x - set.b();
    let (row, violation) = r
        .iter()
        .copied()
        .enumerate()
        .fold((0, f64::NEG_INFINITY), |acc, (i, v)| if v > acc.1 { (i, v) } else { acc });
    Err(invalid(p.clone(), Reason::NotInSet { set: name, row, violation }))
}

#[cfg(test)]
mod tests;
