//! Options of the invariant-set iterations and of the verifiers.
//!
//! This module owns what goes into the computations of the crate:
//! [`Options`] of [`crate::max_rpi`], [`crate::max_rci`] and
//! [`crate::grow_rci`] (tolerance, iteration cap, time budget, parallelism,
//! LP engine, projection, margin), with its [`Parallelism`] and
//! [`Projection`] choices and the [`LpEngine`] of `polytope` (re-exported),
//! and the [`VerifyOptions`] of [`crate::verify_rci`] and
//! [`crate::verify_rci_sampled`]. What comes out is in [`crate::report`].
//! It depends on no other module of the crate.

use polytope::Tol;
pub use polytope::lp::LpEngine;
use std::time::Duration;

/// How independent work is spread over threads: the LPs of the set
/// iterations (redundancy and containment tests, verifier points) and,
/// above this crate, the per-mode QP solves of an online step
/// (`anytime::Controller`). One enum for the whole workspace; each options
/// struct states its own default.
///
/// Every variant gives the same results bit for bit (the pieces of work
/// are independent and are combined in a fixed order); they differ in wall
/// time only.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Parallelism {
    /// On the calling thread, in order.
    Sequential,
    /// On rayon's global pool (the calling thread takes part); the set
    /// iterations hand out chunks, each reusing one LP solver.
    Rayon,
    /// Whichever of the two is faster where it is used. The set iterations
    /// read it as [`Parallelism::Rayon`] (their LP batches always outweigh
    /// the hand-off); an online controller measures both on its own tables
    /// (`anytime::Controller::calibrate`) and runs sequentially until then.
    Auto,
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
    /// Which LP engine runs the row tests (support values of one polytope in
    /// many directions): [`LpEngine::Simplex`] (the default), the certified
    /// warm-started dense simplex of [`polytope::Polytope::support_points`]
    /// with clarabel as fallback; [`LpEngine::Clarabel`], one clarabel
    /// interior-point LP per test (the previous path, kept as a reference for
    /// tests and benchmarks).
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
    /// Compute block-separable problems block by block (`crate::structure`):
    /// [`crate::max_rci`] and [`crate::max_rpi`] return the product of the
    /// blocks' sets when the problem splits (exact), and [`crate::max_rci`]
    /// starts its outside-in iteration from that product when only rows of
    /// the constraint set couple the blocks ([`crate::Structure`] says
    /// which). `false` computes on the whole state.
    pub exploit_structure: bool,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            tol: Tol::DEFAULT,
            max_iter: 1000,
            time_budget: None,
            parallelism: Parallelism::Rayon,
            lp: LpEngine::default(),
            projection: Projection::default(),
            margin: 0.0,
            exploit_structure: true,
        }
    }
}

/// Whether the budget is spent, or would be by an iteration as long as the
/// previous one (`last`).
pub(crate) fn over_budget(budget: Option<Duration>, elapsed: Duration, last: Duration) -> bool {
    budget.is_some_and(|b| elapsed >= b || elapsed + last > b)
}

/// Options of [`crate::verify_rci`] and [`crate::verify_rci_sampled`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VerifyOptions {
    /// Accepted violation.
    pub tol: Tol,
    /// [`crate::verify_rci_sampled`] only: random directions maximized over
    /// the set (on top of its facet normals and the coordinate directions).
    pub directions: usize,
    /// [`crate::verify_rci_sampled`] only: random convex combinations of the
    /// extreme points found.
    pub combinations: usize,
    /// [`crate::verify_rci_sampled`] only: seed of the deterministic
    /// direction generator.
    pub seed: u64,
    /// How the per-point LPs of [`crate::verify_rci_sampled`] are run.
    pub parallelism: Parallelism,
}

impl Default for VerifyOptions {
    fn default() -> Self {
        VerifyOptions {
            tol: Tol::DEFAULT,
            directions: 256,
            combinations: 64,
            seed: 1,
            parallelism: Parallelism::Rayon,
        }
    }
}
