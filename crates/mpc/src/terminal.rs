//! Terminal invariant sets $\mathcal C(\delta, \varepsilon)$ and their cache.
//!
//! This module owns the terminal-set types: [`TerminalOptions`] (which method),
//! [`TerminalSet`] (the set and how it was obtained), [`TerminalKey`] (a
//! SHA-256 digest of every input the set depends on) and the
//! [`TerminalStore`] cache with [`MemoryStore`] and [`FileStore`].
//! $\mathcal C(\delta, \varepsilon)$ is a robust control invariant set inside
//! $\mathcal Z_N(\varepsilon, \varepsilon)$ for $z^+ = \hat A z + \hat B u +
//! L_N\hat F\hat w$, $\hat w \in \widehat{\mathcal W}(\varepsilon, \varepsilon)$
//! (paper eq. 13).
//!
//! # Design
//! [`FileStore`] is the only code below `sim` that touches the file system:
//! offline sets take seconds to minutes, and a second run of the same
//! scenario should not redo them. It writes one small text file per key
//! (floats in Rust's shortest round-trip notation) and treats any unreadable
//! or malformed file as a cache miss; write failures are silent (the set is
//! then just recomputed next time).

use faer::{Col, Mat, MatRef};
use polytope::{Norm, Polytope, Support, Tol};
use sha2::{Digest, Sha256};
use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::Mutex;
use std::time::Duration;

/// Which terminal set to compute.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum TerminalChoice {
    /// The maximal RCI set by the outside-in recursion $\Omega \leftarrow
    /// \Omega \cap \mathrm{Pre}(\Omega)$ (paper Section VI-B). When it does not
    /// converge within `max_iter`, fall back to [`TerminalChoice::InsideOutGrowth`]
    /// if `fallback` is set, else fail with
    /// [`crate::Error::TerminalNotConverged`]. A non-converged outside-in
    /// iterate is never used.
    MaxRci {
        /// Fall back to inside-out growth on non-convergence.
        fallback: bool,
    },
    /// Inside-out growth $K \leftarrow \mathcal Z_N \cap \mathrm{Pre}(K)$ from
    /// the maximal RPI set of the LQR closed loop; every iterate is RCI.
    InsideOutGrowth,
    /// The maximal RPI set of $z^+ = (\hat A + \hat B K) z + L_N\hat F\hat w$
    /// (Gilbert–Tan), which is RCI with $\kappa(z) = K z$.
    MaxRpiLqr,
    /// A set supplied by the caller, who asserts it is RCI; it is checked by
    /// the verifier when `verify` is set.
    Given(Polytope),
}

impl Default for TerminalChoice {
    fn default() -> Self {
        TerminalChoice::MaxRci { fallback: true }
    }
}

/// Options of the terminal-set computation.
#[derive(Debug, Clone, PartialEq)]
pub struct TerminalOptions {
    /// The method.
    pub choice: TerminalChoice,
    /// Iteration cap of the outside-in RCI recursion.
    pub max_iter: usize,
    /// Iteration cap of the Gilbert–Tan RPI recursion (the case study needs
    /// 150–175 steps).
    pub rpi_max_iter: usize,
    /// Iteration cap of the inside-out growth; 0 means "use the LQR RPI set
    /// itself" wherever growth would run (the fallback of
    /// [`TerminalChoice::MaxRci`] and [`TerminalChoice::InsideOutGrowth`]).
    pub growth_iter: usize,
    /// The tolerance of every predicate (containment, emptiness, convergence).
    pub tol: Tol,
    /// Run the invariance verifier on the result and record its worst margin.
    pub verify: bool,
    /// Wall-clock budget of each invariant-set recursion (checked between
    /// iterations); an outside-in run stopped by it counts as not converged.
    pub time_budget: Option<Duration>,
}

impl Default for TerminalOptions {
    fn default() -> Self {
        TerminalOptions {
            choice: TerminalChoice::default(),
            max_iter: 50,
            rpi_max_iter: 1000,
            growth_iter: 0,
            tol: Tol::DEFAULT,
            verify: true,
            time_budget: None,
        }
    }
}

/// How a terminal set was obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum TerminalMethod {
    /// Converged outside-in maximal RCI set.
    MaxRci,
    /// Inside-out growth from the LQR RPI set; `converged` when the growth
    /// reached a fixed point (then it is the maximal RCI set containing the seed).
    InsideOutGrowth {
        /// Whether the growth reached a fixed point.
        converged: bool,
    },
    /// The maximal RPI set of the LQR closed loop.
    MaxRpiLqr,
    /// Supplied by the caller.
    Given,
}

impl TerminalMethod {
    fn tag(self) -> &'static str {
        match self {
            TerminalMethod::MaxRci => "MaxRci",
            TerminalMethod::InsideOutGrowth { converged: true } => "InsideOutGrowth+",
            TerminalMethod::InsideOutGrowth { converged: false } => "InsideOutGrowth-",
            TerminalMethod::MaxRpiLqr => "MaxRpiLqr",
            TerminalMethod::Given => "Given",
        }
    }
    fn from_tag(s: &str) -> Option<Self> {
        Some(match s {
            "MaxRci" => TerminalMethod::MaxRci,
            "InsideOutGrowth+" => TerminalMethod::InsideOutGrowth { converged: true },
            "InsideOutGrowth-" => TerminalMethod::InsideOutGrowth { converged: false },
            "MaxRpiLqr" => TerminalMethod::MaxRpiLqr,
            "Given" => TerminalMethod::Given,
            _ => return None,
        })
    }
}

/// A terminal invariant set and the record of its computation.
#[derive(Debug, Clone, PartialEq)]
pub struct TerminalSet {
    /// $\mathcal C(\delta, \varepsilon)$ (redundant rows removed).
    pub set: Polytope,
    /// How it was obtained.
    pub method: TerminalMethod,
    /// Iterations of the recursion that produced it (summed over phases).
    pub iterations: usize,
    /// Number of rows of `set`.
    pub facets: usize,
    /// Wall time of the computation (of the original run, for a cached set).
    pub elapsed: Duration,
    /// Worst invariance margin found by the verifier (≥ −tol means it holds),
    /// `None` when not verified.
    pub verified: Option<f64>,
}

/// A SHA-256 digest (lower-case hex) of every input a terminal set depends
/// on: $\hat A$, $\hat B$, $L_N\hat F$, the data of
/// $\widehat{\mathcal W}(\varepsilon, \varepsilon)$ ($A$, the norm, ε and the
/// support values of $\mathcal W$ on a fixed probe set of directions),
/// $\mathcal Z_N(\varepsilon, \varepsilon)$, the LQR gain, the options and the
/// crate version.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct TerminalKey(pub String);

impl std::fmt::Display for TerminalKey {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

/// Everything that determines a terminal set, hashed into a [`TerminalKey`].
pub(crate) struct KeyInputs<'a> {
    pub a_hat: MatRef<'a, f64>,
    pub b_hat: MatRef<'a, f64>,
    pub lf_n: MatRef<'a, f64>,
    pub a: MatRef<'a, f64>,
    pub w: &'a dyn Support,
    pub norm: Norm,
    pub eps: f64,
    pub z_n: &'a Polytope,
    pub gain: MatRef<'a, f64>,
    pub opts: &'a TerminalOptions,
}

fn hash_mat(h: &mut Sha256, name: &str, m: MatRef<'_, f64>) {
    h.update(name.as_bytes());
    h.update((m.nrows() as u64).to_le_bytes());
    h.update((m.ncols() as u64).to_le_bytes());
    for j in 0..m.ncols() {
        for i in 0..m.nrows() {
            h.update(m[(i, j)].to_bits().to_le_bytes());
        }
    }
}

/// Fixed probe directions for fingerprinting a support-function set: ±e_i
/// and 16 directions from a fixed linear congruential sequence.
fn probe_directions(n: usize) -> Mat<f64> {
    let mut state: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut next = move || {
        state =
            state.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
        ((state >> 11) as f64) / ((1u64 << 53) as f64) * 2.0 - 1.0
    };
    let extra = 16;
    let mut m = Mat::zeros(n, 2 * n + extra);
    for i in 0..n {
        m[(i, 2 * i)] = 1.0;
        m[(i, 2 * i + 1)] = -1.0;
    }
    for j in 0..extra {
        for i in 0..n {
            m[(i, 2 * n + j)] = next();
        }
    }
    m
}

impl<'a> KeyInputs<'a> {
    pub(crate) fn key(&self) -> crate::Result<TerminalKey> {
        let mut h = Sha256::new();
        h.update(b"anytime-rmpc/mpc/terminal/v1/");
        h.update(env!("CARGO_PKG_VERSION").as_bytes());
        hash_mat(&mut h, "Ahat", self.a_hat);
        hash_mat(&mut h, "Bhat", self.b_hat);
        hash_mat(&mut h, "LNF", self.lf_n);
        hash_mat(&mut h, "A", self.a);
        let probes = probe_directions(self.w.dim());
        let hw = self.w.support_many(probes.as_ref())?;
        hash_mat(&mut h, "hW", hw.as_mat());
        h.update(format!("{:?}", self.norm).as_bytes());
        h.update(self.eps.to_bits().to_le_bytes());
        hash_mat(&mut h, "ZN.A", self.z_n.a());
        hash_mat(&mut h, "ZN.b", self.z_n.b().as_mat());
        hash_mat(&mut h, "K", self.gain);
        let o = self.opts;
        match &o.choice {
            TerminalChoice::Given(c) => {
                h.update(b"Given");
                hash_mat(&mut h, "C.A", c.a());
                hash_mat(&mut h, "C.b", c.b().as_mat());
            }
            other => h.update(format!("{other:?}").as_bytes()),
        }
        h.update((o.max_iter as u64).to_le_bytes());
        h.update((o.rpi_max_iter as u64).to_le_bytes());
        h.update((o.growth_iter as u64).to_le_bytes());
        h.update(o.tol.abs.to_bits().to_le_bytes());
        h.update(o.tol.rel.to_bits().to_le_bytes());
        h.update([o.verify as u8]);
        h.update(format!("{:?}", o.time_budget).as_bytes());
        let digest = h.finalize();
        let hex: String = digest.iter().map(|b| format!("{b:02x}")).collect();
        Ok(TerminalKey(hex))
    }
}

/// A cache of terminal sets.
pub trait TerminalStore: Send + Sync {
    /// The set stored under `key`, if any.
    fn load(&self, key: &TerminalKey) -> Option<TerminalSet>;
    /// Stores `set` under `key` (best effort).
    fn store(&self, key: &TerminalKey, set: &TerminalSet);
}

/// An in-memory [`TerminalStore`].
#[derive(Debug, Default)]
pub struct MemoryStore {
    map: Mutex<HashMap<TerminalKey, TerminalSet>>,
}

impl MemoryStore {
    /// An empty store.
    pub fn new() -> Self {
        Self::default()
    }
    /// Number of stored sets.
    pub fn len(&self) -> usize {
        self.map.lock().map(|m| m.len()).unwrap_or(0)
    }
    /// Whether nothing is stored.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

impl TerminalStore for MemoryStore {
    fn load(&self, key: &TerminalKey) -> Option<TerminalSet> {
        self.map.lock().ok()?.get(key).cloned()
    }
    fn store(&self, key: &TerminalKey, set: &TerminalSet) {
        if let Ok(mut m) = self.map.lock() {
            m.insert(key.clone(), set.clone());
        }
    }
}

/// A [`TerminalStore`] writing one text file `<dir>/<key>.cset` per set
/// (see the module's `# Design`). The directory is created on first store.
#[derive(Debug, Clone)]
pub struct FileStore {
    /// The cache directory.
    pub dir: PathBuf,
}

const HEADER: &str = "anytime-rmpc terminal-set v1";

impl FileStore {
    /// A store in `dir`.
    pub fn new(dir: impl Into<PathBuf>) -> Self {
        FileStore { dir: dir.into() }
    }
    fn path(&self, key: &TerminalKey) -> PathBuf {
        self.dir.join(format!("{}.cset", key.0))
    }
}

/// The text form of a terminal set.
pub(crate) fn encode(set: &TerminalSet) -> String {
    use std::fmt::Write;
    let p = &set.set;
    let mut s = String::new();
    let _ = writeln!(s, "{HEADER}");
    let _ = writeln!(s, "method {}", set.method.tag());
    let _ = writeln!(s, "iterations {}", set.iterations);
    let _ = writeln!(s, "elapsed_ns {}", set.elapsed.as_nanos());
    match set.verified {
        Some(v) => {
            let _ = writeln!(s, "verified {v:?}");
        }
        None => {
            let _ = writeln!(s, "verified none");
        }
    }
    let _ = writeln!(s, "shape {} {}", p.nrows(), p.dim());
    for i in 0..p.nrows() {
        for j in 0..p.dim() {
            let _ = write!(s, "{:?} ", p.a()[(i, j)]);
        }
        let _ = writeln!(s, "{:?}", p.b()[i]);
    }
    s
}

/// Parses [`encode`]'s output; `None` on any malformation.
pub(crate) fn decode(text: &str) -> Option<TerminalSet> {
    let mut lines = text.lines();
    if lines.next()? != HEADER {
        return None;
    }
    let mut field = |name: &str| -> Option<String> {
        let l = lines.next()?;
        l.strip_prefix(name)?.strip_prefix(' ').map(str::to_owned)
    };
    let method = TerminalMethod::from_tag(&field("method")?)?;
    let iterations: usize = field("iterations")?.parse().ok()?;
    let elapsed = Duration::from_nanos(field("elapsed_ns")?.parse::<u64>().ok()?);
    let v = field("verified")?;
    let verified = if v == "none" { None } else { Some(v.parse::<f64>().ok()?) };
    let shape = field("shape")?;
    let mut it = shape.split(' ');
    let rows: usize = it.next()?.parse().ok()?;
    let dim: usize = it.next()?.parse().ok()?;
    let mut a = Mat::zeros(rows, dim);
    let mut b = Col::zeros(rows);
    for i in 0..rows {
        let l = lines.next()?;
        let vals: Vec<f64> =
            l.split(' ').map(|t| t.parse::<f64>()).collect::<Result<_, _>>().ok()?;
        if vals.len() != dim + 1 {
            return None;
        }
        for j in 0..dim {
            a[(i, j)] = vals[j];
        }
        b[i] = vals[dim];
    }
    let set = Polytope::new(a, b).ok()?;
    Some(TerminalSet { facets: set.nrows(), set, method, iterations, elapsed, verified })
}

impl TerminalStore for FileStore {
    fn load(&self, key: &TerminalKey) -> Option<TerminalSet> {
        let text = std::fs::read_to_string(self.path(key)).ok()?;
        decode(&text)
    }
    fn store(&self, key: &TerminalKey, set: &TerminalSet) {
        if std::fs::create_dir_all(&self.dir).is_err() {
            return;
        }
        // Write to a temporary name and rename, so readers never see half a file.
        let tmp = self.dir.join(format!("{}.tmp{}", key.0, std::process::id()));
        if std::fs::write(&tmp, encode(set)).is_ok()
            && std::fs::rename(&tmp, self.path(key)).is_err()
        {
            let _ = std::fs::remove_file(&tmp);
        }
    }
}

/// The data of eq. (13) for one mode.
pub(crate) struct TerminalProblem<'a> {
    pub a_hat: MatRef<'a, f64>,
    pub b_hat: MatRef<'a, f64>,
    /// $L_N \hat F \widehat{\mathcal W}(\varepsilon, \varepsilon)$ in $\mathbb R^{n+m}$.
    pub w: std::sync::Arc<dyn Support + Send + Sync>,
    pub z_n: &'a Polytope,
    pub gain: MatRef<'a, f64>,
}

fn no_rci_set() -> crate::Error {
    crate::Error::EmptySet {
        stage: crate::EmptyStage::Invariant,
        row: 0,
        violation: f64::INFINITY,
        diagnostics: Box::default(),
    }
}

fn map_err(e: invariant::Error) -> crate::Error {
    match e {
        invariant::Error::EmptySet { .. } | invariant::Error::DisturbanceTooLarge => no_rci_set(),
        other => crate::Error::Invariant(other),
    }
}

/// Computes $\mathcal C(\delta, \varepsilon)$ by `opts.choice`.
/// `progress(iteration, facets)` is called per iteration
/// (`facets == usize::MAX` announces verification).
pub(crate) fn compute(
    p: &TerminalProblem<'_>,
    opts: &TerminalOptions,
    progress: &mut dyn FnMut(usize, usize),
) -> crate::Result<TerminalSet> {
    use invariant::{Options, System, Termination};
    use std::ops::ControlFlow;
    let start = std::time::Instant::now();
    let sys = System::new(p.a_hat.to_owned(), p.b_hat.to_owned(), p.w.clone())?;
    let inv = |max_iter| Options {
        tol: opts.tol,
        max_iter,
        time_budget: opts.time_budget,
        ..Default::default()
    };
    let mut offset = 0usize;
    let mut cb = |pr: &invariant::Progress, offset: usize| {
        progress(offset + pr.iterations, pr.facets);
        ControlFlow::Continue(())
    };
    let rpi_then_grow = |cb: &mut dyn FnMut(&invariant::Progress, usize) -> ControlFlow<()>,
                         offset: usize,
                         grow: bool|
     -> crate::Result<(Polytope, TerminalMethod, usize)> {
        let cl = sys.closed_loop(p.gain);
        let rpi = invariant::max_rpi(&cl, p.z_n, &inv(opts.rpi_max_iter), |pr| cb(pr, offset))
            .map_err(|e| match e {
                invariant::Error::NotConverged(b) => crate::Error::TerminalNotConverged {
                    method: TerminalMethod::MaxRpiLqr,
                    iterations: b.iterations,
                },
                other => map_err(other),
            })?;
        if !grow || opts.growth_iter == 0 {
            return Ok((rpi.set, TerminalMethod::MaxRpiLqr, rpi.iterations));
        }
        let off2 = offset + rpi.iterations;
        let g = invariant::grow_rci(&sys, p.z_n, None, &rpi.set, &inv(opts.growth_iter), |pr| {
            cb(pr, off2)
        })
        .map_err(map_err)?;
        let converged = g.termination == Termination::Converged;
        Ok((g.set, TerminalMethod::InsideOutGrowth { converged }, rpi.iterations + g.iterations))
    };
    let (set, method, iterations) = match &opts.choice {
        TerminalChoice::Given(c) => (c.clone(), TerminalMethod::Given, 0),
        TerminalChoice::MaxRpiLqr => rpi_then_grow(&mut cb, 0, false)?,
        TerminalChoice::InsideOutGrowth => rpi_then_grow(&mut cb, 0, true)?,
        TerminalChoice::MaxRci { fallback } => {
            match invariant::max_rci(&sys, p.z_n, None, &inv(opts.max_iter), |pr| cb(pr, 0)) {
                Ok(r) if r.termination == Termination::Converged => {
                    (r.set, TerminalMethod::MaxRci, r.iterations)
                }
                Ok(r) => {
                    // Defensive: an outside-in report that is not converged is never used.
                    if !*fallback {
                        return Err(crate::Error::TerminalNotConverged {
                            method: TerminalMethod::MaxRci,
                            iterations: r.iterations,
                        });
                    }
                    offset += r.iterations;
                    let (s, m, it) = rpi_then_grow(&mut cb, offset, true)?;
                    (s, m, it + offset)
                }
                Err(invariant::Error::NotConverged(b)) => {
                    if !*fallback {
                        return Err(crate::Error::TerminalNotConverged {
                            method: TerminalMethod::MaxRci,
                            iterations: b.iterations,
                        });
                    }
                    offset += b.iterations;
                    let (s, m, it) = rpi_then_grow(&mut cb, offset, true)?;
                    (s, m, it + offset)
                }
                Err(e) => return Err(map_err(e)),
            }
        }
    };
    let verified = if opts.verify {
        progress(iterations, usize::MAX);
        let v = match method {
            TerminalMethod::MaxRpiLqr => {
                invariant::verify_feedback(&sys, p.gain, &set, None, opts.tol)?
            }
            _ => invariant::verify_rci(
                &sys,
                &set,
                None,
                &invariant::VerifyOptions { tol: opts.tol, ..Default::default() },
            )?,
        };
        Some(v.worst_margin)
    } else {
        None
    };
    Ok(TerminalSet {
        facets: set.nrows(),
        set,
        method,
        iterations,
        elapsed: start.elapsed(),
        verified,
    })
}
