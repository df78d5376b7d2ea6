//! Terminal invariant sets $\mathcal C(\delta, \varepsilon)$ and their cache.
//!
//! This module owns the terminal-set types: [`TerminalOptions`] (which method),
//! [`TerminalSet`] (the set and how it was obtained), [`TerminalKey`] (a
//! SHA-256 digest of every input the set depends on) and the
//! [`TerminalStore`] cache trait with the in-memory [`MemoryStore`] (file
//! stores live above this crate, e.g. `sim::store::FileStore`).
//! $\mathcal C(\delta, \varepsilon)$ is a robust control invariant set inside
//! $\mathcal Z_N(\varepsilon, \varepsilon)$ for $z^+ = \hat A z + \hat B u +
//! L_N\hat F\hat w$, $\hat w \in \widehat{\mathcal W}(\varepsilon, \varepsilon)$
//! (paper eq. 13).
//!
//! # Design
//! This module does no I/O: a store is any [`TerminalStore`], and the
//! key is a fingerprint of the data (see [`TerminalKey`]).

use crate::DisturbanceSet;
use crate::disturbance::DisturbanceData;
use faer::{Col, Mat, MatRef};
use invariant::{Options, System, Termination};
use polytope::serde_faer::MatData;
use polytope::{Polytope, Support, Tol};
use std::collections::HashMap;
use std::ops::ControlFlow;
use std::sync::Mutex;
use std::time::Duration;

pub mod method;

use method::{TerminalChoice, TerminalMethod, TerminalOptions};

/// A terminal invariant set and the record of its computation.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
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
    /// (Not serialized, so that equal tables are equal bytes: zero for a
    /// set read from a tables file.)
    #[serde(skip)]
    pub elapsed: Duration,
    /// Worst invariance margin found by the verifier (≥ −tol means it holds),
    /// `None` when not verified.
    pub verified: Option<f64>,
    /// Whether the recursion that produced `set` computed it as a product
    /// of the blocks' sets of a block-separable problem, or started from one
    /// ([`invariant::Structure`]); `None` when not known: a set read from a
    /// store or a tables file, or one the caller supplied. (Not serialized,
    /// like `elapsed`: the set is the same whichever way it was computed.)
    #[serde(skip)]
    pub structure: Option<invariant::Structure>,
}

/// The fingerprint ([`wire::Fingerprint`]: SHA-256 over a layout tag and
/// postcard, lower-case hex) of every input a terminal set depends on:
/// $\hat A$, $\hat B$, $L_N\hat F$, $A$, the data of $\mathcal W$
/// ([`DisturbanceSet::to_data`]), the error shape and ε (which with $A$ and
/// $\mathcal W$ define $\widehat{\mathcal W}(\varepsilon, \varepsilon)$),
/// $\mathcal Z_N(\varepsilon, \varepsilon)$, the LQR gain, the method and
/// its caps, the tolerance, and the version of the key layout. No computed
/// value enters it, so it is stable across machines, builds and LP solvers,
/// and only equal data share a key. A disturbance set of a type of your own
/// (no data form) has no key: its terminal sets are computed every time,
/// never cached.
#[derive(
    Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize,
)]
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
    pub w: &'a dyn DisturbanceSet,
    pub shape: &'a crate::error_shape::ErrorShape,
    pub eps: f64,
    pub z_n: &'a Polytope,
    pub gain: MatRef<'a, f64>,
    pub opts: &'a TerminalOptions,
    pub tol: Tol,
}

/// The encoded form of [`KeyInputs`]: the part a key's fingerprint holds.
#[derive(serde::Serialize)]
struct KeyData<'a> {
    a_hat: MatData,
    b_hat: MatData,
    lf_n: MatData,
    a: MatData,
    w: DisturbanceData,
    shape: &'a crate::error_shape::ErrorShape,
    eps: f64,
    z_n: &'a Polytope,
    gain: MatData,
    opts: &'a TerminalOptions,
    tol: (f64, f64),
}

/// The layout tag of a key: its version changes whenever what enters a key
/// changes, so a store never hands back a set under another layout's key.
const KEY_LAYOUT: &str = "anytime-rmpc/mpc/terminal-key/v3";

impl KeyInputs<'_> {
    /// The key, `None` for a disturbance set without a data form (or data
    /// that postcard cannot encode): such a terminal set is not cached.
    pub(crate) fn key(&self) -> Option<TerminalKey> {
        let data = KeyData {
            a_hat: MatData::from(self.a_hat),
            b_hat: MatData::from(self.b_hat),
            lf_n: MatData::from(self.lf_n),
            a: MatData::from(self.a),
            w: self.w.to_data()?,
            shape: self.shape,
            eps: self.eps,
            z_n: self.z_n,
            gain: MatData::from(self.gain),
            opts: self.opts,
            tol: (self.tol.abs, self.tol.rel),
        };
        let f = wire::Fingerprint::new(KEY_LAYOUT).part(&data).ok()?;
        Some(TerminalKey(f.hex()))
    }
}

/// A terminal set as a [`TerminalStore`] keeps it: the rows $H$, $h$ of
/// $\{z : Hz \le h\}$ bit for bit as the recursion produced them, and the
/// record of the computation.
///
/// # Architecture invariant
/// A build uses [`TerminalRecord::to_terminal_set`] of the record, whether
/// it computed the set or read it from a store: the rows go through
/// [`Polytope::new`] exactly once on every path, so a computed set and one
/// read back from any store (memory, a file, the shipped sets) are one
/// value, bit for bit (before, a set read from a file was renormalized a
/// second time and decided differently in the last bits from the same set
/// computed in the run).
#[derive(Debug, Clone, PartialEq)]
pub struct TerminalRecord {
    /// The rows $H$ (one per facet; unit norm up to round-off).
    pub a: Mat<f64>,
    /// The right-hand side $h$.
    pub b: Col<f64>,
    /// How it was obtained.
    pub method: TerminalMethod,
    /// Iterations of the recursion that produced it (summed over phases).
    pub iterations: usize,
    /// Wall time of the original computation.
    pub elapsed: Duration,
    /// Worst invariance margin found by the verifier, `None` when not verified.
    pub verified: Option<f64>,
}

impl TerminalRecord {
    /// The record of `set`, its rows copied bit for bit.
    pub fn of(set: &TerminalSet) -> Self {
        TerminalRecord {
            a: set.set.a().to_owned(),
            b: set.set.b().to_owned(),
            method: set.method,
            iterations: set.iterations,
            elapsed: set.elapsed,
            verified: set.verified,
        }
    }

    /// The terminal set of the record: its rows through [`Polytope::new`]
    /// (the one normalization every path applies).
    ///
    /// # Errors
    /// [`polytope::Error`] if the rows are not a polytope (no rows, a zero
    /// or non-finite row: a corrupted record).
    pub fn to_terminal_set(&self) -> polytope::Result<TerminalSet> {
        let set = Polytope::new(self.a.clone(), self.b.clone())?;
        Ok(TerminalSet {
            facets: set.nrows(),
            set,
            method: self.method,
            iterations: self.iterations,
            elapsed: self.elapsed,
            verified: self.verified,
            structure: None,
        })
    }
}

/// A cache of terminal sets. A store must hand back a record exactly as it
/// was stored (every bit of every row): see [`TerminalRecord`].
pub trait TerminalStore: Send + Sync {
    /// The record stored under `key`, if any.
    fn load(&self, key: &TerminalKey) -> Option<TerminalRecord>;
    /// Stores `record` under `key` (best effort).
    fn store(&self, key: &TerminalKey, record: &TerminalRecord);
}

/// An in-memory [`TerminalStore`].
#[derive(Debug, Default)]
pub struct MemoryStore {
    map: Mutex<HashMap<TerminalKey, TerminalRecord>>,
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
    fn load(&self, key: &TerminalKey) -> Option<TerminalRecord> {
        self.map.lock().ok()?.get(key).cloned()
    }
    fn store(&self, key: &TerminalKey, record: &TerminalRecord) {
        if let Ok(mut m) = self.map.lock() {
            m.insert(key.clone(), record.clone());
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

/// The invariant-set recursion `method` ended with the empty set.
fn emptied_by(method: TerminalMethod) -> crate::Error {
    crate::Error::EmptySet {
        stage: crate::EmptyStage::Invariant,
        cause: crate::EmptyCause::Recursion { method },
        diagnostics: Box::default(),
    }
}

fn map_err(e: invariant::Error, method: TerminalMethod) -> crate::Error {
    match e {
        invariant::Error::EmptySet { .. } | invariant::Error::DisturbanceTooLarge => {
            emptied_by(method)
        }
        invariant::Error::NotConverged(b) if b.termination == invariant::Termination::Stopped => {
            crate::Error::Cancelled
        }
        other => crate::Error::Invariant(other),
    }
}

/// Computes $\mathcal C(\delta, \varepsilon)$ by `opts.choice`.
/// `progress(iteration, facets)` is called per iteration
/// (`facets == usize::MAX` announces verification).
pub(crate) fn compute(
    p: &TerminalProblem<'_>,
    opts: &TerminalOptions,
    tol: Tol,
    progress: &mut dyn FnMut(usize, usize) -> ControlFlow<()>,
) -> crate::Result<TerminalSet> {
    let start = std::time::Instant::now();
    let sys = System::new(p.a_hat.to_owned(), p.b_hat.to_owned(), p.w.clone())?;
    let (set, method, iterations, structure) = match &opts.choice {
        TerminalChoice::Given(c) => (c.clone(), TerminalMethod::Given, 0, None),
        TerminalChoice::MaxRpiLqr => rpi_then_grow(&sys, p, opts, tol, progress, 0, false)?,
        TerminalChoice::InsideOutGrowth => rpi_then_grow(&sys, p, opts, tol, progress, 0, true)?,
        TerminalChoice::MaxRci { fallback } => {
            max_rci_or_fallback(&sys, p, opts, tol, progress, *fallback)?
        }
    };
    let verified = if opts.verify {
        Some(verified_margin(&sys, p, &set, method, tol, iterations, progress)?)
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
        structure,
    })
}

/// A terminal set, how it was obtained, the iterations of its recursions
/// and its [`invariant::Structure`] (`None` for a given set).
type Computed = (Polytope, TerminalMethod, usize, Option<invariant::Structure>);

/// The options of one invariant-set recursion of the terminal set: the MPC's
/// tolerance `tol`, the iteration cap `max_iter` and the time budget of
/// `opts`.
pub(crate) fn recursion_options(tol: Tol, max_iter: usize, opts: &TerminalOptions) -> Options {
    Options { tol, max_iter, time_budget: opts.time_budget, ..Default::default() }
}

/// The maximal RPI set of the closed loop $z^+ = (\hat A + \hat B K) z +
/// L_N\hat F\hat w$ (Gilbert–Tan) and, when `grow` is set and
/// `opts.growth_iter > 0`, its inside-out growth
/// $K \leftarrow \mathcal Z_N \cap \mathrm{Pre}(K)$: `(set, method,
/// iterations, structure)` (the RPI set's structure, or
/// [`invariant::Structure::Whole`] for a grown set). Iterations are reported to `progress` counted from
/// `offset`.
///
/// # Errors
/// [`crate::Error::TerminalNotConverged`] when the RPI recursion stops
/// unconverged, [`crate::Error::Cancelled`] when `progress` stops a
/// recursion; the other errors of the recursions (see [`map_err`]).
fn rpi_then_grow(
    sys: &System,
    p: &TerminalProblem<'_>,
    opts: &TerminalOptions,
    tol: Tol,
    progress: &mut dyn FnMut(usize, usize) -> ControlFlow<()>,
    offset: usize,
    grow: bool,
) -> crate::Result<Computed> {
    let cl = sys.closed_loop(p.gain);
    let rpi_opts = recursion_options(tol, opts.rpi_max_iter, opts);
    let rpi =
        invariant::max_rpi(&cl, p.z_n, &rpi_opts, |pr| progress(offset + pr.iterations, pr.facets))
            .map_err(|e| match e {
                invariant::Error::NotConverged(b) if b.termination != Termination::Stopped => {
                    crate::Error::TerminalNotConverged {
                        method: TerminalMethod::MaxRpiLqr,
                        iterations: b.iterations,
                    }
                }
                other => map_err(other, TerminalMethod::MaxRpiLqr),
            })?;
    if !grow || opts.growth_iter == 0 {
        return Ok((rpi.set, TerminalMethod::MaxRpiLqr, rpi.iterations, Some(rpi.structure)));
    }
    let off2 = offset + rpi.iterations;
    let grow_opts = recursion_options(tol, opts.growth_iter, opts);
    let g = invariant::grow_rci(sys, p.z_n, None, &rpi.set, &grow_opts, |pr| {
        progress(off2 + pr.iterations, pr.facets)
    })
    .map_err(|e| map_err(e, TerminalMethod::InsideOutGrowth { converged: false }))?;
    if g.termination == Termination::Stopped {
        return Err(crate::Error::Cancelled);
    }
    let converged = g.termination == Termination::Converged;
    let method = TerminalMethod::InsideOutGrowth { converged };
    Ok((g.set, method, rpi.iterations + g.iterations, Some(g.structure)))
}

/// The maximal RCI set by the outside-in recursion $\Omega \leftarrow \Omega
/// \cap \mathrm{Pre}(\Omega)$ when it converges within `opts.max_iter`;
/// otherwise, with `fallback`, the LQR RPI set grown inside-out
/// ([`rpi_then_grow`], its iterations counted after the outside-in ones):
/// `(set, method, iterations, structure)`. A non-converged outside-in iterate is never
/// used.
///
/// # Errors
/// [`crate::Error::TerminalNotConverged`] without `fallback` when the
/// recursion does not converge, [`crate::Error::Cancelled`] when `progress`
/// stops it; the errors of [`rpi_then_grow`] and of the recursion (see
/// [`map_err`]).
fn max_rci_or_fallback(
    sys: &System,
    p: &TerminalProblem<'_>,
    opts: &TerminalOptions,
    tol: Tol,
    progress: &mut dyn FnMut(usize, usize) -> ControlFlow<()>,
    fallback: bool,
) -> crate::Result<Computed> {
    let rci_opts = recursion_options(tol, opts.max_iter, opts);
    let mut offset = 0usize;
    match invariant::max_rci(sys, p.z_n, None, &rci_opts, |pr| progress(pr.iterations, pr.facets)) {
        Ok(r) if r.termination == Termination::Converged => {
            Ok((r.set, TerminalMethod::MaxRci, r.iterations, Some(r.structure)))
        }
        Ok(r) if r.termination == Termination::Stopped => Err(crate::Error::Cancelled),
        Ok(r) => {
            // Defensive: an outside-in report that is not converged is never used.
            if !fallback {
                return Err(crate::Error::TerminalNotConverged {
                    method: TerminalMethod::MaxRci,
                    iterations: r.iterations,
                });
            }
            offset += r.iterations;
            let (s, m, it, st) = rpi_then_grow(sys, p, opts, tol, progress, offset, true)?;
            Ok((s, m, it + offset, st))
        }
        Err(invariant::Error::NotConverged(b)) if b.termination != Termination::Stopped => {
            if !fallback {
                return Err(crate::Error::TerminalNotConverged {
                    method: TerminalMethod::MaxRci,
                    iterations: b.iterations,
                });
            }
            offset += b.iterations;
            let (s, m, it, st) = rpi_then_grow(sys, p, opts, tol, progress, offset, true)?;
            Ok((s, m, it + offset, st))
        }
        Err(e) => Err(map_err(e, TerminalMethod::MaxRci)),
    }
}

/// The verifier's worst margin of the terminal set `set` (announced to
/// `progress` as `(iterations, usize::MAX)`): exact RPI verification of the
/// LQR closed loop for [`TerminalMethod::MaxRpiLqr`], exact RCI
/// verification otherwise (paper eq. 13a).
///
/// # Errors
/// [`crate::Error::Cancelled`] when `progress` stops; the verifier's errors.
fn verified_margin(
    sys: &System,
    p: &TerminalProblem<'_>,
    set: &Polytope,
    method: TerminalMethod,
    tol: Tol,
    iterations: usize,
    progress: &mut dyn FnMut(usize, usize) -> ControlFlow<()>,
) -> crate::Result<f64> {
    if progress(iterations, usize::MAX).is_break() {
        return Err(crate::Error::Cancelled);
    }
    let v = match method {
        TerminalMethod::MaxRpiLqr => invariant::verify_feedback(sys, p.gain, set, None, tol)?,
        _ => invariant::verify_rci(
            sys,
            set,
            None,
            &invariant::VerifyOptions { tol, ..Default::default() },
        )?,
    };
    Ok(v.worst_margin)
}

#[cfg(test)]
mod tests;
