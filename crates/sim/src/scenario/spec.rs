//! The parts of a scenario file: plant, modes, sets, costs, feedback,
//! estimator, terminal set (plain data, as written in TOML).

use std::path::PathBuf;

use polytope::Norm;
use serde::{Deserialize, Serialize};

use super::error_set::{EpsSpec, ErrorSpec};

/// The plant and its sampling period: continuous time (the default, $A_c$
/// and $B_c$, sampled with each mode's delay by paper eq. 2) or discrete
/// time (`kind = "discrete"`: the sampled $A$ and $B$ at the period, with
/// the delays 0 and T only; see [`PlantKind`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlantSpec {
    /// Continuous or discrete time (default continuous).
    #[serde(default, skip_serializing_if = "PlantKind::is_continuous")]
    pub kind: PlantKind,
    /// $A_c$ (or $A$ for a discrete plant), `n × n`, row-major.
    pub a: Vec<Vec<f64>>,
    /// $B_c$ (or $B$ for a discrete plant), `n × m`, row-major.
    pub b: Vec<Vec<f64>>,
    /// Sampling period $T > 0$ in seconds.
    pub period: f64,
    /// Names of the states, one per state, unique and non-empty (default
    /// `x1`…`xn`): used in messages, outputs and figures.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub states: Vec<String>,
    /// Names of the inputs, one per input, unique and non-empty (default
    /// `u1`…`um`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub inputs: Vec<String>,
    /// Units of the states, one per state (`""`: none; default: none).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub state_units: Vec<String>,
    /// Units of the inputs, one per input (`""`: none; default: none).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub input_units: Vec<String>,
}

impl PlantSpec {
    /// The names and units of the states and inputs as written (missing
    /// names are `x1`…`xn`, `u1`…`um` through [`mpc::Names`]' accessors).
    pub fn names(&self) -> mpc::Names {
        mpc::Names {
            states: self.states.clone(),
            inputs: self.inputs.clone(),
            state_units: self.state_units.clone(),
            input_units: self.input_units.clone(),
        }
    }
}

/// How `[plant] a` and `b` are read.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PlantKind {
    /// $\dot x = A_c x + B_c u$; every mode's delay $\delta \in [0, T]$ is
    /// applied exactly by paper eq. (2).
    #[default]
    Continuous,
    /// $x_{k+1} = A x_k + B u_k + w_k$ at the period $T$ (e.g. from
    /// identification). A discrete $(A, B)$ fixes the input over the whole
    /// period, so a mode's delay must be 0 (the new input from the sampling
    /// instant: $B_1 = 0$, $B_2 = B$) or T (one period late: $B_1 = B$,
    /// $B_2 = 0$); any other delay is rejected, since splitting the period
    /// needs $A_c$. The disturbance set $\mathcal W$ is, as for a
    /// continuous plant, the set of the discrete $w_k$.
    Discrete,
}

impl PlantKind {
    /// Whether this is the default, [`PlantKind::Continuous`].
    pub fn is_continuous(&self) -> bool {
        *self == PlantKind::Continuous
    }
}

/// One estimator mode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModeSpec {
    /// Worst-case delay $\delta \in [0, T]$ (seconds).
    pub delay: f64,
    /// Error bound: a number $\varepsilon \ge 0$ (the paper's ball in
    /// `error_norm`, or the scale of `error`), or one radius $r_s \ge 0$
    /// per state (the box $|e_s| \le r_s$).
    pub eps: EpsSpec,
    /// Estimation cost $\pi(\delta) \ge 0$ per step (default 0).
    #[serde(default)]
    pub penalty: f64,
    /// The unit shape $\bar{\mathcal E}$ of the error set
    /// $\varepsilon\bar{\mathcal E}$ (default: the ball of `error_norm`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<ErrorSpec>,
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
    /// Bounds on outputs $y = C x + D u$ (default none): rows of
    /// $\mathcal S$ where $D = 0$, mixed rows on $(x_k, u_k)$ otherwise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub output: Option<OutputSpec>,
    /// Rate limits $lo \le u_k - u_{k-1} \le hi$ (default none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rate: Option<RateSpec>,
}

/// Rate limits $lo_i \le u_{k,i} - u_{k-1,i} \le hi_i$, one pair per input,
/// at every step: $u_{k-1}$ is the input of the previous step (`u_prev` at
/// the first), $u_k$ the one decided at step $k$. They are rows on
/// $(z_k, u_k)$ of problem (9), exact at the first stage and tightened at
/// the later ones by the shifted candidate's feedback (`mpc::mixed`), so
/// Theorem 2 covers them; they need `[terminal] method = "max-rpi-lqr"`
/// and `lo ≤ 0 ≤ hi`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RateSpec {
    /// Lower bounds, `m` entries (≤ 0).
    pub lo: Vec<f64>,
    /// Upper bounds, `m` entries (≥ 0).
    pub hi: Vec<f64>,
}

/// Bounds $lo \le y \le hi$ on the outputs $y = C x + D u$ of the plant.
///
/// With $D = 0$ (or `d` left out) each output bound is a row on $x$: the
/// rows $\pm c_i^\top x \le \pm$ bound are added to $\mathcal S$, and are
/// then tightened, checked and reported as every row of $\mathcal S$ is
/// (eq. 10, 12, 14), so Theorem 2 covers them. An output whose row of $D$
/// is not zero is $y_k = C x_k + D u_k$ with $u_k$ the input decided at
/// step $k$ (applied at $kT + \delta$; the discrete-time convention): a
/// mixed row on $(x_k, u_k)$ at every stage, tightened on its $x$ part
/// (`mpc::mixed`); such rows need `[terminal] method = "max-rpi-lqr"`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSpec {
    /// $C$, `p × n`, row-major (no zero row).
    pub c: Vec<Vec<f64>>,
    /// $D$, `p × m` (default zero).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub d: Option<Vec<Vec<f64>>>,
    /// Lower bounds, `p` entries.
    pub lo: Vec<f64>,
    /// Upper bounds, `p` entries ($lo \le hi$).
    pub hi: Vec<f64>,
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

/// Stage cost $\ell(x, u) = x^\top Q x + u^\top R u$, plus the optional
/// rate cost $\Delta u^\top R_\Delta \Delta u$ on $\Delta u_j = u_j -
/// u_{j-1}$.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CostSpec {
    /// $Q \succeq 0$, `n × n`.
    pub q: Vec<Vec<f64>>,
    /// $R \succ 0$, `m × m`.
    pub r: Vec<Vec<f64>>,
    /// $R_\Delta \succeq 0$, `m × m` (default none): the weight of $\Delta
    /// u_j = u_j - u_{j-1}$ at every stage $j = 0..N$ of problem (9), with
    /// $u_{-1}$ the previously applied input that the expanded state
    /// carries (eq. 8).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rate: Option<Vec<Vec<f64>>>,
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

impl EstimatorSpec {
    /// The models given by a name alone (the command line's `--estimator`,
    /// a campaign's `grid.estimator`).
    pub const NAMED: [&'static str; 3] = ["uniform", "vertex", "zero"];

    /// The model of a name of [`EstimatorSpec::NAMED`].
    pub fn from_name(name: &str) -> Option<EstimatorSpec> {
        match name {
            "uniform" => Some(EstimatorSpec::Uniform {}),
            "vertex" => Some(EstimatorSpec::Vertex {}),
            "zero" => Some(EstimatorSpec::Zero {}),
            _ => None,
        }
    }

    /// The name of the model (`replay` for a replay file).
    pub fn name(&self) -> &'static str {
        match self {
            EstimatorSpec::Uniform {} => "uniform",
            EstimatorSpec::Vertex {} => "vertex",
            EstimatorSpec::Zero {} => "zero",
            EstimatorSpec::Replay { .. } => "replay",
        }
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
