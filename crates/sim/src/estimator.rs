//! Simulated anytime estimator: the errors $e_k$ with $\hat x_k = x_k + e_k$
//! and $e_k \in \mathcal E(\varepsilon_k)$.
//!
//! This module owns the estimator models of a scenario and the process-noise
//! sampler for $w_k \in \mathcal W$ of paper eq. (2)–(3), and the reader of
//! replay files (recorded errors and recorded process noise alike). Every model draws a
//! *normalized* error $\tilde e_k$ with $\|\tilde e_k\| \le 1$ and applies
//! $e_k = \varepsilon_k \tilde e_k$, so that runs of different controllers
//! with the same seed see the same random stream (common random numbers),
//! whatever modes they choose.

use std::path::Path;
use std::sync::Arc;

use faer::{Col, ColRef};
use mpc::ErrorShape;
use polytope::Norm;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::scenario::{DisturbanceSpec, EstimatorSpec, FieldPath, Reason, ScenarioError, Segment};

/// Slack allowed on ‖ẽ‖ ≤ 1 for replayed errors (CSV round-off).
pub const REPLAY_NORM_SLACK: f64 = 1e-9;

/// Draws $e_k = \varepsilon_k \tilde e_k$.
#[derive(Debug, Clone)]
pub struct Estimator {
    model: Model,
    norm: Norm,
    n: usize,
    rng: ChaCha8Rng,
}

#[derive(Debug, Clone)]
enum Model {
    Uniform,
    Vertex,
    Zero,
    /// The rows of a replay (read once, shared by every run) and the next one.
    Replay {
        rows: Arc<Vec<Vec<f64>>>,
        next: usize,
    },
}

impl Estimator {
    /// The estimator of `spec` for `n` states, error norm `norm`, seeded
    /// with `seed`. A replay file is read and checked here: `n` values per
    /// row, finite, $\|\tilde e_k\| \le 1$ (+ [`REPLAY_NORM_SLACK`]), at least
    /// `steps` rows.
    ///
    /// # Errors
    /// [`ScenarioError::Io`] if the file cannot be read,
    /// [`ScenarioError::Invalid`] on `estimator.path` for bad content (the
    /// error names the file).
    pub fn new(
        spec: &EstimatorSpec,
        norm: Norm,
        n: usize,
        seed: u64,
        steps: usize,
    ) -> Result<Self, ScenarioError> {
        let model = match spec {
            EstimatorSpec::Uniform {} => Model::Uniform,
            EstimatorSpec::Vertex {} => Model::Vertex,
            EstimatorSpec::Zero {} => Model::Zero,
            EstimatorSpec::Replay { path } => {
                let check = |r: usize, v: &[f64]| {
                    let nv = norm.of(ColRef::from_slice(v));
                    (nv > 1.0 + REPLAY_NORM_SLACK)
                        .then_some(Reason::NormAboveOne { row: r, norm: nv })
                };
                Model::Replay {
                    rows: Arc::new(read_replay(path, &replay_field(), n, steps, check)?),
                    next: 0,
                }
            }
        };
        Ok(Estimator { model, norm, n, rng: ChaCha8Rng::seed_from_u64(seed) })
    }

    /// The same model at the start of the stream of `seed` (a replay starts
    /// again at its first row; its rows are shared, not copied).
    #[must_use]
    pub fn with_seed(&self, seed: u64) -> Self {
        let model = match &self.model {
            Model::Replay { rows, .. } => Model::Replay { rows: rows.clone(), next: 0 },
            m => m.clone(),
        };
        Estimator { model, norm: self.norm, n: self.n, rng: ChaCha8Rng::seed_from_u64(seed) }
    }

    /// The next normalized error $\tilde e_k$ ($\|\tilde e_k\| \le 1$).
    pub fn next_normalized(&mut self) -> Col<f64> {
        let n = self.n;
        match &mut self.model {
            Model::Zero => Col::zeros(n),
            Model::Uniform => uniform_in_ball(&mut self.rng, self.norm, n),
            Model::Vertex => vertex_of_ball(&mut self.rng, self.norm, n),
            Model::Replay { rows, next } => {
                // `new` checked there are at least `steps` rows; past them
                // the replay wraps around.
                let r = &rows[*next % rows.len()];
                *next += 1;
                Col::from_fn(n, |i| r[i])
            }
        }
    }

    /// The next error $e_k = \varepsilon_k \tilde e_k \in \mathcal E(\varepsilon_k)$.
    pub fn next_error(&mut self, eps: f64) -> Col<f64> {
        let mut e = self.next_normalized();
        for v in e.iter_mut() {
            *v *= eps;
        }
        e
    }
}

/// The error set $\varepsilon\bar{\mathcal E}$ of one mode as the sampler
/// draws from it, with the vertices of a polytope shape found once.
#[derive(Debug, Clone)]
pub struct ModeErrors {
    eps: f64,
    shape: ErrorShape,
    /// The vertices of a polytope shape (unit scale) and their bounding box.
    vertices: Option<Arc<Vertices>>,
}

/// The vertices of a polytope shape and the box `[lo, hi]` around them.
#[derive(Debug)]
struct Vertices {
    points: Vec<Col<f64>>,
    lo: Col<f64>,
    hi: Col<f64>,
}

impl ModeErrors {
    /// The error set `eps`·`shape` in $\mathbb R^n$.
    ///
    /// # Errors
    /// [`mpc::Error::BadErrorShape`] for a shape that fails
    /// [`ErrorShape::validate`].
    pub fn new(eps: f64, shape: ErrorShape, n: usize) -> mpc::Result<Self> {
        let vertices = match &shape {
            ErrorShape::Polytope(_) => {
                let v = shape.vertices(n)?.unwrap_or_default();
                let lo = Col::from_fn(n, |s| v.iter().map(|p| p[s]).fold(f64::INFINITY, f64::min));
                let hi =
                    Col::from_fn(n, |s| v.iter().map(|p| p[s]).fold(f64::NEG_INFINITY, f64::max));
                Some(Arc::new(Vertices { points: v, lo, hi }))
            }
            _ => {
                shape.validate(n)?;
                None
            }
        };
        Ok(ModeErrors { eps, shape, vertices })
    }

    /// ε.
    pub fn eps(&self) -> f64 {
        self.eps
    }
    /// The unit shape $\bar{\mathcal E}$.
    pub fn shape(&self) -> &ErrorShape {
        &self.shape
    }
}

impl Estimator {
    /// The next error $e_k \in \varepsilon_k\bar{\mathcal E}_k$ of the mode
    /// whose error set is `set`. A ball is [`Estimator::next_error`], draw
    /// for draw; a box or weighted ball maps the draw $\tilde e_k$ in the
    /// unit ∞-ball (box) or ball of its norm by $e_s = \varepsilon u_s \tilde
    /// e_s$ (uniform draws stay uniform, vertices stay vertices); a polytope
    /// draws a random vertex (`vertex`) or a uniform point by rejection in
    /// the box of its vertices (`uniform`, at most 1,000 tries, then the mean
    /// of the vertices). A replayed row is used as $\tilde e_k$ for balls
    /// and boxes (a scenario with a replay refuses the other shapes).
    pub fn next_error_in(&mut self, set: &ModeErrors) -> Col<f64> {
        let n = self.n;
        let (base, stretch): (Norm, &[f64]) = match &set.shape {
            ErrorShape::Ball(_) => return self.next_error(set.eps),
            ErrorShape::Box(u) => (Norm::Inf, u),
            ErrorShape::Weighted { norm, weights } => (*norm, weights),
            ErrorShape::Polytope(_) => return self.next_in_polytope(set),
        };
        let t = match &mut self.model {
            Model::Zero => Col::zeros(n),
            Model::Uniform => uniform_in_ball(&mut self.rng, base, n),
            Model::Vertex => vertex_of_ball(&mut self.rng, base, n),
            Model::Replay { .. } => self.next_normalized(),
        };
        Col::from_fn(n, |s| set.eps * stretch[s] * t[s])
    }

    fn next_in_polytope(&mut self, set: &ModeErrors) -> Col<f64> {
        let n = self.n;
        let Some(v) = set.vertices.as_deref() else { return Col::zeros(n) };
        let Vertices { points: vs, lo, hi } = v;
        if vs.is_empty() {
            return Col::zeros(n);
        }
        let unit = match &self.model {
            Model::Vertex => vs[self.rng.random_range(0..vs.len())].clone(),
            Model::Uniform => {
                let inside = |p: &Col<f64>| match &set.shape {
                    ErrorShape::Polytope(q) => q.max_violation(p.as_ref()) <= 0.0,
                    _ => true,
                };
                let mut found = None;
                for _ in 0..1000 {
                    let p = Col::from_fn(n, |s| {
                        lo[s] + (hi[s] - lo[s]) * self.rng.random_range(0.0..=1.0)
                    });
                    if inside(&p) {
                        found = Some(p);
                        break;
                    }
                }
                found.unwrap_or_else(|| {
                    Col::from_fn(n, |s| vs.iter().map(|p| p[s]).sum::<f64>() / vs.len() as f64)
                })
            }
            Model::Zero | Model::Replay { .. } => Col::zeros(n),
        };
        Col::from_fn(n, |s| set.eps * unit[s])
    }
}

/// A point distributed uniformly in the unit ball of `norm` in $\mathbb R^n$.
pub fn uniform_in_ball(rng: &mut ChaCha8Rng, norm: Norm, n: usize) -> Col<f64> {
    match norm {
        Norm::Inf => Col::from_fn(n, |_| rng.random_range(-1.0..=1.0)),
        Norm::One => {
            // (E_1, …, E_n) / (E_1 + … + E_{n+1}) with E_i ~ Exp(1) is uniform
            // on the simplex {y ≥ 0, Σ y ≤ 1}; random signs fill the ball.
            let ex: Vec<f64> = (0..=n).map(|_| -(1.0 - rng.random::<f64>()).ln()).collect();
            let sum: f64 = ex.iter().sum();
            Col::from_fn(n, |i| {
                let s = if rng.random::<bool>() { 1.0 } else { -1.0 };
                s * ex[i] / sum
            })
        }
        Norm::Two => {
            let mut d = gaussian(rng, n);
            let len = d.norm_l2();
            let r = rng.random::<f64>().powf(1.0 / n as f64);
            let scale = if len > 0.0 { r / len } else { 0.0 };
            for v in d.iter_mut() {
                *v *= scale;
            }
            d
        }
    }
}

/// A random extreme point of the unit ball of `norm`: sign vectors for ∞,
/// $\pm e_i$ for 1, a uniformly distributed point of the sphere for 2.
pub fn vertex_of_ball(rng: &mut ChaCha8Rng, norm: Norm, n: usize) -> Col<f64> {
    match norm {
        Norm::Inf => Col::from_fn(n, |_| if rng.random::<bool>() { 1.0 } else { -1.0 }),
        Norm::One => {
            let i = rng.random_range(0..n);
            let s = if rng.random::<bool>() { 1.0 } else { -1.0 };
            Col::from_fn(n, |j| if j == i { s } else { 0.0 })
        }
        Norm::Two => {
            let mut d = gaussian(rng, n);
            let len = d.norm_l2();
            if len == 0.0 {
                return Col::from_fn(n, |j| if j == 0 { 1.0 } else { 0.0 });
            }
            for v in d.iter_mut() {
                *v /= len;
            }
            d
        }
    }
}

/// Standard normal samples (Box–Muller).
fn gaussian(rng: &mut ChaCha8Rng, n: usize) -> Col<f64> {
    Col::from_fn(n, |_| {
        let u1: f64 = 1.0 - rng.random::<f64>(); // (0, 1]
        let u2: f64 = rng.random::<f64>();
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    })
}

/// Draws $w_k$ uniformly from $\mathcal W$ ($0$ for `none`), or replays
/// recorded process noise.
#[derive(Debug, Clone)]
pub struct Disturbance {
    spec: DisturbanceSpec,
    n: usize,
    rng: ChaCha8Rng,
    /// The rows of a replay (read once, shared by every run) and the next one.
    rows: Arc<Vec<Vec<f64>>>,
    next: usize,
}

impl Disturbance {
    /// The sampler of `spec` in $\mathbb R^n$, on stream 1 of `seed` (the
    /// estimator uses stream 0), for a run of `steps` steps. A replay file
    /// is read and checked here: `n` finite values per row, each row in
    /// $\mathcal W = [lo, hi]$, at least `steps` rows.
    ///
    /// # Errors
    /// [`ScenarioError::Io`] if the replay file cannot be read,
    /// [`ScenarioError::Invalid`] on `disturbance.path` for bad content (the
    /// error names the file).
    pub fn new(
        spec: &DisturbanceSpec,
        n: usize,
        seed: u64,
        steps: usize,
    ) -> Result<Self, ScenarioError> {
        let rows = match spec {
            DisturbanceSpec::Replay { path, lo, hi } => {
                let check = |r: usize, v: &[f64]| {
                    let bad = (0..v.len()).find(|&i| v[i] < lo[i] || v[i] > hi[i])?;
                    Some(Reason::OutsideW { row: r, index: bad, value: v[bad] })
                };
                let field = FieldPath(vec![Segment::Key("disturbance"), Segment::Key("path")]);
                read_replay(path, &field, n, steps, check)?
            }
            _ => Vec::new(),
        };
        Ok(Disturbance {
            spec: spec.clone(),
            n,
            rng: stream_1(seed),
            rows: Arc::new(rows),
            next: 0,
        })
    }

    /// The same sampler at the start of the stream of `seed` (a replay
    /// starts again at its first row; its rows are shared, not copied).
    #[must_use]
    pub fn with_seed(&self, seed: u64) -> Self {
        Disturbance {
            spec: self.spec.clone(),
            n: self.n,
            rng: stream_1(seed),
            rows: self.rows.clone(),
            next: 0,
        }
    }

    /// The next $w_k$.
    pub fn sample(&mut self) -> Col<f64> {
        match &self.spec {
            DisturbanceSpec::None {} => Col::zeros(self.n),
            DisturbanceSpec::Box { lo, hi } => Col::from_fn(self.n, |i| {
                if lo[i] < hi[i] { self.rng.random_range(lo[i]..=hi[i]) } else { lo[i] }
            }),
            DisturbanceSpec::Ball { norm, radius } => {
                let mut w = uniform_in_ball(&mut self.rng, norm.norm(), self.n);
                for v in w.iter_mut() {
                    *v *= radius;
                }
                w
            }
            DisturbanceSpec::Replay { .. } => {
                // `new` checked there are at least `steps` rows; past them
                // the replay wraps around.
                let r = &self.rows[self.next % self.rows.len()];
                self.next += 1;
                Col::from_fn(self.n, |i| r[i])
            }
        }
    }
}

/// Stream 1 of `seed` (the estimator draws from stream 0).
fn stream_1(seed: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(1);
    rng
}

fn replay_field() -> FieldPath {
    FieldPath(vec![Segment::Key("estimator"), Segment::Key("path")])
}

fn replay_err(file: &Path, field: &FieldPath, reason: Reason) -> ScenarioError {
    ScenarioError::Invalid { file: Some(file.to_path_buf()), field: field.clone(), reason }
}

/// Reads a replay file (recorded errors or process noise): one row per
/// step, `n` comma-separated values; blank lines and lines starting with
/// `#` are skipped. The first such line is a header, and skipped, only if
/// **none** of its fields parses as a number (e.g. `e1,e2,e3,e4`); any other
/// line that does not parse is an error naming it, so a data line with a
/// typo can never be taken for a header and shift the sequence. Every row
/// must be finite and pass `check` (row index, values).
fn read_replay(
    path: &Path,
    field: &FieldPath,
    n: usize,
    steps: usize,
    check: impl Fn(usize, &[f64]) -> Option<Reason>,
) -> Result<Vec<Vec<f64>>, ScenarioError> {
    let text = std::fs::read_to_string(path)
        .map_err(|source| ScenarioError::Io { file: path.to_path_buf(), source })?;
    let err = |reason| replay_err(path, field, reason);
    // The csv crate reads the records (comments `#`, blank lines skipped,
    // fields trimmed); each row is deserialized by serde as a typed row of
    // numbers. An optional header is a first record with no number at all.
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .comment(Some(b'#'))
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    let mut rows = Vec::new();
    let mut seen_content = false;
    let mut last_line = 0;
    for record in reader.records() {
        let Ok(record) = record else {
            return Err(err(Reason::Unparsable { line: last_line + 1 }));
        };
        let line = record.position().map_or(last_line + 1, |p| p.line() as usize);
        last_line = line;
        if record.iter().all(str::is_empty) {
            continue;
        }
        let Ok(vals) = record.deserialize::<Vec<f64>>(None) else {
            let is_header = !seen_content && record.iter().all(|f| f.parse::<f64>().is_err());
            seen_content = true;
            if is_header {
                continue;
            }
            return Err(err(Reason::Unparsable { line }));
        };
        seen_content = true;
        let r = rows.len();
        if vals.len() != n {
            return Err(err(Reason::RowLength { row: r, expected: n, found: vals.len() }));
        }
        if let Some((j, &value)) = vals.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(err(Reason::NonFinite { index: r * n + j, value }));
        }
        if let Some(reason) = check(r, &vals) {
            return Err(err(reason));
        }
        rows.push(vals);
    }
    if rows.len() < steps {
        return Err(err(Reason::TooShort { found: rows.len(), needed: steps }));
    }
    Ok(rows)
}

#[cfg(test)]
mod tests;
