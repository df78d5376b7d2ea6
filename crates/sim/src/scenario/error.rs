//! Errors of scenario files: where ([`FieldPath`]) and why ([`Reason`]).

use std::fmt;
use std::path::{Path, PathBuf};

/// One segment of a [`FieldPath`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Segment {
    /// A table key.
    Key(&'static str),
    /// A 0-based array index.
    Index(usize),
    /// The `[[modes]]` table of the mode with this 0-based index, written
    /// `modes[<index + 1>]`: modes are numbered from 1 everywhere (as
    /// `initial_mode`, `fixed-mode-<i>`, the trace's `mode` column and every
    /// message do), field paths included.
    Mode(usize),
}

/// The path of a field inside a scenario, e.g. `modes[2].delay` (mode 2;
/// modes count from 1, other array indices such as `x0[0]` from 0).
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct FieldPath(pub Vec<Segment>);

impl FieldPath {
    /// The path of a top-level key, e.g. `steps`.
    pub fn key(k: &'static str) -> Self {
        FieldPath(vec![Segment::Key(k)])
    }
    pub(crate) fn then(&self, k: &'static str) -> Self {
        let mut v = self.0.clone();
        v.push(Segment::Key(k));
        FieldPath(v)
    }
    /// The path of mode `i` (0-based), written `modes[<i + 1>]`.
    pub fn mode(i: usize) -> Self {
        FieldPath(vec![Segment::Mode(i)])
    }
    pub(crate) fn at(&self, i: usize) -> Self {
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
                Segment::Mode(j) if i == 0 => write!(f, "modes[{}]", j + 1)?,
                Segment::Mode(j) => write!(f, ".modes[{}]", j + 1)?,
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
    /// A per-state list (a vector ε, a box's radii, weights, a polytope
    /// row) has the wrong length.
    #[error("expected {expected} entries (one per state), found {found}")]
    PerState {
        /// The number of states n.
        expected: usize,
        /// Length found.
        found: usize,
    },
    /// A weight of a weighted error ball is not positive.
    #[error("{value} must be positive (a weight stretches the unit ball along its state)")]
    NotPositive {
        /// The value found.
        value: f64,
    },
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
    #[error("not inside {set}: {bound} is violated by {}", mpc::names::number(*.violation))]
    NotInSet {
        /// The set (`"S"`, `"U"`).
        set: &'static str,
        /// The most violated row of the set's H-representation (0-based).
        row: usize,
        /// That row by its meaning, with the scenario's names
        /// (`omega ≤ 2 rad/s`, see [`mpc::Names`]).
        bound: String,
        /// The violation (distance, as rows are normalized).
        violation: f64,
    },
    /// A list of names or units with the wrong number of entries.
    #[error("expected {expected} entries (one per {per}), found {found}")]
    PerItem {
        /// The number of states or inputs.
        expected: usize,
        /// Length found.
        found: usize,
        /// `"state"` or `"input"`.
        per: &'static str,
    },
    /// An empty (or blank) name.
    #[error("a name must not be empty")]
    EmptyName,
    /// A name given twice (among the states and inputs together).
    #[error("`{name}` is already the name of `plant.{first}`; names must be unique")]
    DuplicateName {
        /// The name.
        name: String,
        /// Where it was given first (`states[0]`).
        first: String,
    },
    /// A matrix of the wrong shape.
    #[error(
        "expected an n × m matrix, {} × {} ({}), found {found_rows} × {found_cols}",
        .rows,
        .cols.map_or_else(|| "m".to_owned(), |c| c.to_string()),
        .what
    )]
    MatrixShape {
        /// The rows expected.
        rows: usize,
        /// The columns expected (`None`: not known yet).
        cols: Option<usize>,
        /// What the rows and columns are.
        what: &'static str,
        /// Rows found.
        found_rows: usize,
        /// Columns found (of the first row of another length, or of the
        /// first row).
        found_cols: usize,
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
    /// A size whose memory would exceed [`MEMORY_LIMIT_BYTES`](super::MEMORY_LIMIT_BYTES) (estimated
    /// before anything is allocated).
    #[error("{value} would need about {} MiB for {what}, above the limit of {} MiB", .bytes / (1 << 20), .limit / (1 << 20))]
    TooLarge {
        /// The value given.
        value: usize,
        /// What the memory is for.
        what: &'static str,
        /// The estimate, in bytes.
        bytes: u64,
        /// [`MEMORY_LIMIT_BYTES`](super::MEMORY_LIMIT_BYTES).
        limit: u64,
    },
    /// A magnitude that offline or online arithmetic would overflow with.
    #[error("{value:e} is above the limit {limit:e}: {what} would overflow")]
    Magnitude {
        /// The value given (or derived from it).
        value: f64,
        /// The largest magnitude allowed.
        limit: f64,
        /// What would overflow.
        what: &'static str,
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
    /// A set-point that is not a steady state of the plant (`[setpoint]`).
    #[error(
        "x_s is not a steady state of the plant: {} {}, the row of `{state}` in {} is left at \
         {} (a distance in state units; at most the tolerance 1e-7, relative above 1, is \
         allowed)",
        if *.given { "with the given u_s" } else { "with the best (least-squares) u_s" },
        if *.given { "of setpoint.u" } else { "computed from it" },
        if *.discrete { "(A − I) x_s + B u_s = 0" } else { "A x_s + B u_s = 0" },
        mpc::names::number(*.residual)
    )]
    NotSteady {
        /// The state whose row has the largest residual (by name).
        state: String,
        /// That residual divided by the norm of the row.
        residual: f64,
        /// Whether the plant is discrete.
        discrete: bool,
        /// Whether `u` was given (else computed).
        given: bool,
    },
    /// A set-point that is not strictly inside $\mathcal S$.
    #[error(
        "x_s is not in the interior of S: {bound} holds with margin {} (a set-point must lie \
         inside S by more than the tolerance 1e-7)",
        mpc::names::number(*.margin)
    )]
    NotInterior {
        /// The row of $\mathcal S$ by its meaning.
        bound: String,
        /// Its margin $b - a^\top x_s$ (negative: outside).
        margin: f64,
    },
    /// A steady input outside $\mathcal U$.
    #[error(
        "the steady input u_s = {} ({}) is not inside U: {bound} is violated by {}",
        .input,
        if *.given { "as given" } else { "computed from setpoint.x" },
        mpc::names::number(*.violation)
    )]
    SteadyInputOutside {
        /// $u_s$, written out.
        input: String,
        /// Whether `setpoint.u` was given.
        given: bool,
        /// The most violated row of $\mathcal U$ by its meaning.
        bound: String,
        /// The violation (a distance).
        violation: f64,
    },
    /// A set-point at which a mode's first problem is infeasible.
    #[error(
        "the set-point is not admissible for mode {}: {detail} (bounds in deviations from the \
         set-point)",
        .mode + 1
    )]
    SetpointInadmissible {
        /// The mode (0-based; written from 1).
        mode: usize,
        /// The constraint that cannot be met, by its meaning.
        detail: String,
    },
    /// A mode's delay that a discrete-time plant cannot represent.
    #[error(
        "the plant is discrete (kind = \"discrete\"), which admits only the delays 0 and the \
         period {period} (the new input at the sampling instant, or one period late), found \
         {delay}; a delay within the period needs the plant in continuous time (kind = \
         \"continuous\", A_c and B_c)"
    )]
    DiscreteDelay {
        /// The delay found.
        delay: f64,
        /// The sampling period.
        period: f64,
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
    // An unknown key or variant near a valid one is followed by "did you
    // mean `horizon`?" (see `suggest`).
    #[error(
        "{}: {error}{}",
        file.as_deref().map_or_else(|| "<scenario>".into(), |f| f.display().to_string()),
        super::suggest::hint(error)
    )]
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
    pub fn with_file(self, f: &Path) -> Self {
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

pub(crate) fn invalid(field: FieldPath, reason: Reason) -> ScenarioError {
    ScenarioError::Invalid { file: None, field, reason }
}
