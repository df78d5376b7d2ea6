//! Options, progress and reports of the invariant-set iterations.
//!
//! This module owns the data that goes in and out of [`crate::max_rpi`],
//! [`crate::max_rci`] and [`crate::grow_rci`]: [`Options`] (tolerance,
//! iteration cap, time budget, parallelism), the [`Progress`] handed to the
//! progress callback after every iteration, and the [`Report`] with its typed
//! [`Termination`] reason and the [`Method`] that produced the set.

use crate::bracket::Bracket;
use crate::verify::Verdict;
use polytope::{Polytope, Tol};
use std::time::Duration;

/// How independent LPs (redundancy and containment tests, verifier points)
/// are run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Parallelism {
    /// On the calling thread.
    Sequential,
    /// On rayon's global pool, in chunks (each chunk reuses one LP solver).
    #[default]
    Rayon,
}

/// Which LP engine decides the row tests of the iterations (support values
/// of one polytope in many directions).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum LpEngine {
    /// The certified warm-started dense simplex of
    /// [`polytope::Polytope::support_points`], with clarabel as fallback.
    #[default]
    Simplex,
    /// One clarabel interior-point LP per test (the previous path, kept as
    /// a reference for tests and benchmarks).
    Clarabel,
}

/// Which projection computes $\mathrm{Pre}$.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Projection {
    /// [`polytope::Polytope::project`]: an LP walk over the polygon's edges
    /// for two-dimensional outputs, the shadow (facet-graph) projection for
    /// more (both cost in proportion to the output's facets),
    /// Fourier–Motzkin as the fallback; and for [`crate::max_rci`] the
    /// incremental engine, which carries the lifted set and its facet graph
    /// from one iteration to the next.
    #[default]
    Auto,
    /// Fourier–Motzkin for every output dimension (the previous path, kept
    /// as a reference for tests and benchmarks).
    FourierMotzkin,
}

/// Options shared by the iterations.
///
/// # Example
/// ```
/// use invariant::Options;
/// let opts = Options { max_iter: 50, ..Default::default() };
/// assert_eq!(opts.max_iter, 50);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// Tolerance of every decision (redundancy, containment, emptiness,
    /// convergence).
    pub tol: Tol,
    /// Largest number of iterations (Gilbert–Tan steps, or applications of
    /// $\mathrm{Pre}$).
    pub max_iter: usize,
    /// Wall-clock budget, checked between iterations: a computation stops
    /// when the budget is spent or when the next iteration, predicted to last
    /// as long as the previous one, would overrun it. One iteration (one
    /// projection) is never interrupted, so a single long iteration can still
    /// overrun.
    pub time_budget: Option<Duration>,
    /// How independent LPs are run.
    pub parallelism: Parallelism,
    /// Which LP engine runs the row tests.
    pub lp: LpEngine,
    /// Which projection computes $\mathrm{Pre}$.
    pub projection: Projection,
    /// Margin $\rho \ge 0$ of the outside-in recursion (a distance):
    /// $\Omega_{k+1} = \mathcal X \cap \mathrm{Pre}(\Omega_k \ominus \rho
    /// \mathbb B)$ (Rungger & Tabuada 2017). With $\rho > 0$ the recursion
    /// stops at a set that is RCI for $\mathcal W \oplus \rho\mathbb B$,
    /// hence certified RCI for $\mathcal W$ with room to spare, inside the
    /// maximal RCI set. `0` computes the maximal RCI set itself.
    pub margin: f64,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            tol: Tol::DEFAULT,
            max_iter: 1000,
            time_budget: None,
            parallelism: Parallelism::default(),
            lp: LpEngine::default(),
            projection: Projection::default(),
            margin: 0.0,
        }
    }
}

/// The algorithm that produced a set.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Method {
    /// Maximal RPI set of a closed loop by Gilbert–Tan's recursion with the
    /// finite-determination test ([`crate::max_rpi`]).
    GilbertTan,
    /// Maximal RCI set by $\Omega \leftarrow \Omega \cap \mathrm{Pre}(\Omega)$
    /// ([`crate::max_rci`]).
    OutsideIn,
    /// RCI set grown by $K \leftarrow \mathcal X \cap \mathrm{Pre}(K)$ from an
    /// RCI seed ([`crate::grow_rci`]).
    InsideOut,
}

impl std::fmt::Display for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Method::GilbertTan => "Gilbert–Tan",
            Method::OutsideIn => "outside-in",
            Method::InsideOut => "inside-out",
        })
    }
}

/// Why an iteration ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Termination {
    /// The convergence test passed up to [`Options::tol`].
    Converged,
    /// [`Options::max_iter`] iterations were performed.
    MaxIterations,
    /// [`Options::time_budget`] was exhausted.
    TimeBudget,
    /// The progress callback returned [`std::ops::ControlFlow::Break`].
    Stopped,
}

impl std::fmt::Display for Termination {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Termination::Converged => "converged",
            Termination::MaxIterations => "iteration cap reached",
            Termination::TimeBudget => "time budget exhausted",
            Termination::Stopped => "stopped by the caller",
        })
    }
}

/// Whether the budget is spent, or would be by an iteration as long as the
/// previous one (`last`).
pub(crate) fn over_budget(budget: Option<Duration>, elapsed: Duration, last: Duration) -> bool {
    budget.is_some_and(|b| elapsed >= b || elapsed + last > b)
}

/// What the progress callback sees after every iteration.
#[derive(Debug, Clone, PartialEq)]
pub struct Progress {
    /// The running algorithm.
    pub method: Method,
    /// Iterations completed so far, those of a run abandoned by a
    /// [`Restart`] included: the count never goes back.
    pub iterations: usize,
    /// Index $k$ of the current iterate ($\Omega_k$, $K_k$ or $O_k$): equal
    /// to `iterations`, but after a restart, where it counts from the
    /// restart's starting set again.
    pub iterate: usize,
    /// Irredundant rows of the current iterate.
    pub facets: usize,
    /// Largest violation of the convergence test in this iteration (a
    /// distance; at most `tol` once converged).
    pub residual: f64,
    /// Time since the computation started.
    pub elapsed: Duration,
    /// Set when the iterations run again from the starting set on another
    /// path (see [`Restart`]).
    pub restart: Option<Restart>,
}

/// A restart of [`crate::max_rci`]: the incremental engine could not
/// certify a step, and the iteration ran again from $\Omega_0 = \mathcal X$
/// on the path of [`Projection::FourierMotzkin`] (each iteration projects the
/// whole lifted set, by [`Options::projection`], and tests the rows of
/// $\mathrm{Pre}$ against the iterate by LP).
///
/// The abandoned iterates are outer bounds like any other, but they are not
/// reported: the report's iterates, iterations and facets are the
/// restarted run's.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct Restart {
    /// Iterations the incremental engine completed before it gave up.
    pub after: usize,
    /// Why it gave up: the error of the step it could not certify
    /// ([`polytope::Error::Unbounded`] for a facet of the lifted set left
    /// without neighbours, [`polytope::Error::Lp`] for an LP without a
    /// certified answer).
    pub reason: polytope::Error,
}

impl std::fmt::Display for Restart {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "the incremental engine gave up after {} iteration{} ({}): restarted from the \
             constraint set with a whole projection per iteration",
            self.after,
            if self.after == 1 { "" } else { "s" },
            self.reason
        )
    }
}

/// The result of an invariant-set computation.
///
/// For [`Method::GilbertTan`] and [`Method::OutsideIn`] a `Report` always has
/// `termination == Converged` (a non-converged iterate comes back as
/// [`crate::Error::NotConverged`]); for [`Method::InsideOut`] any termination
/// is possible and `set` is robust control invariant in every case.
#[derive(Debug, Clone, PartialEq)]
pub struct Report {
    /// The invariant set, with redundant rows removed.
    pub set: Polytope,
    /// Why the computation ended.
    pub termination: Termination,
    /// Which algorithm produced `set`.
    pub method: Method,
    /// Iterations performed: the number of iterates after the starting set
    /// that were computed and kept (for Gilbert–Tan, steps that appended
    /// rows; for outside-in, applications of $\mathrm{Pre}$ that cut the
    /// set; for inside-out, applications of $\mathrm{Pre}$, including the
    /// one that confirmed the fixed point). See
    /// [`Report::determinedness_index`] for the literature's count.
    pub iterations: usize,
    /// Gilbert and Tan's determinedness index $t^\star$ (Gilbert & Tan 1991;
    /// Kolmanovsky & Gilbert 1998): the smallest $t$ with
    /// $O_t = O_{t+1}$, so that $O_\infty = O_{t^\star}$; for the RCI
    /// iterations the same index of their iterates ($\Omega_t =
    /// \Omega_{t+1}$, resp. $K_t = K_{t+1}$). `None` unless converged.
    ///
    /// Conventions: deciding $t^\star$ takes $t^\star + 1$ passes of row
    /// tests (the last one confirms that nothing changes), see
    /// [`Report::passes`]. For [`Method::GilbertTan`] and
    /// [`Method::OutsideIn`] `iterations == t*`; for [`Method::InsideOut`]
    /// `iterations == t* + 1` (its last iteration is the confirming pass).
    pub determinedness_index: Option<usize>,
    /// For [`Method::OutsideIn`], the exact verdict of
    /// [`crate::verify_rci`] on the result (computed from the
    /// $\mathrm{Pre}$ of the final iterate); for [`Method::GilbertTan`], that
    /// of [`crate::verify_rpi`]; `None` for [`Method::InsideOut`], whose
    /// iterates are RCI by construction.
    pub verdict: Option<Verdict>,
    /// Irredundant rows of each iterate: `facets[0]` is the starting set,
    /// `facets[k]` the `k`-th iterate (for Gilbert–Tan, rows kept after
    /// pruning the new ones; the last entry is the irredundant count of
    /// `set`).
    pub facets: Vec<usize>,
    /// Largest violation of the convergence test at the last iteration: at
    /// most `tol` when converged (`-∞` when every test was decided by a
    /// bounding box without an LP). It is at solver-noise level or negative
    /// for a finitely determined set, and positive up to `tol` for one that
    /// converges only geometrically: such an outside-in set is invariant only
    /// up to that distance (see [`crate::max_rci`]).
    pub residual: f64,
    /// Wall-clock time.
    pub elapsed: Duration,
    /// For [`crate::max_rci_bracket`], the gap between `set` (certified) and
    /// an outer bound of the maximal RCI set; `None` otherwise.
    pub bracket: Option<Bracket>,
    /// For [`crate::max_rci`], the restart on the Fourier–Motzkin path when
    /// the incremental engine gave up (`iterations` and `facets` are then
    /// the restarted run's); `None` otherwise.
    pub restart: Option<Restart>,
}

impl Report {
    /// Passes of row tests, the confirming one included: $t^\star + 1$ when
    /// converged (some tools report this number as their iteration count),
    /// `None` otherwise.
    pub fn passes(&self) -> Option<usize> {
        self.determinedness_index.map(|t| t + 1)
    }
}
