//! Typed errors of the `invariant` crate.
//!
//! This module owns [`Error`], the one error type of the crate, and
//! [`OuterBound`], the payload that carries a non-converged outside-in or
//! Gilbert–Tan iterate. Such an iterate contains the maximal invariant set but
//! is not itself invariant, so it only ever travels inside an `Err`, where it
//! cannot be mistaken for a terminal set.

use crate::report::{Method, Restart, Termination};
use polytope::{LpStatus, Polytope, SupportError};
use std::time::Duration;

/// Which input of a computation an error is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Role {
    /// The constraint polytope $\mathcal X$ (the paper's $\mathcal Z_N$).
    Constraints,
    /// The input polytope $\mathcal U$.
    Input,
    /// The disturbance set $\mathcal W$.
    Disturbance,
    /// The seed of the inside-out growth.
    Seed,
    /// A candidate set handed to a verifier (or the inner set of a
    /// [`crate::Bracket`]).
    Candidate,
    /// The outer set of a [`crate::Bracket`].
    Outer,
}

impl std::fmt::Display for Role {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Role::Constraints => "constraint",
            Role::Input => "input",
            Role::Disturbance => "disturbance",
            Role::Seed => "seed",
            Role::Candidate => "candidate",
            Role::Outer => "outer",
        })
    }
}

/// The last iterate of a computation that stopped before its convergence test
/// passed. It is an **outer bound** of the maximal invariant set, never an
/// invariant set itself.
#[derive(Debug, Clone, PartialEq)]
pub struct OuterBound {
    /// The iterate (irredundant): it contains the maximal invariant set.
    pub outer_bound: Polytope,
    /// The algorithm that produced it.
    pub method: Method,
    /// Why the computation stopped (never [`Termination::Converged`]).
    pub termination: Termination,
    /// Iterations performed: `outer_bound` is iterate number `iterations`.
    pub iterations: usize,
    /// Rows of each iterate, starting with the constraint set.
    pub facets: Vec<usize>,
    /// Largest violation of the convergence test at the last iteration.
    pub residual: f64,
    /// Wall-clock time spent.
    pub elapsed: Duration,
    /// The restart of [`crate::max_rci`] on the Fourier–Motzkin path, when
    /// the incremental engine gave up (`iterations` and `facets` are then
    /// the restarted run's).
    pub restart: Option<Restart>,
}

/// Errors of the `invariant` crate.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// Matrices handed to a constructor have inconsistent shapes.
    #[error("{what}: expected {expected}, found {found}")]
    Shape {
        /// Which argument and which of its sizes.
        what: &'static str,
        /// Expected size.
        expected: usize,
        /// Size found.
        found: usize,
    },
    /// A matrix handed to a constructor has a NaN or infinite entry.
    #[error("{what} has a non-finite entry at ({row}, {col})")]
    NonFinite {
        /// Which argument.
        what: &'static str,
        /// Row of the entry.
        row: usize,
        /// Column of the entry.
        col: usize,
    },
    /// A set that must be bounded is not.
    #[error("the {role} set is unbounded")]
    Unbounded {
        /// Which set.
        role: Role,
    },
    /// A set that must be non-empty is empty.
    #[error("the {role} set is empty")]
    EmptyOperand {
        /// Which set.
        role: Role,
    },
    /// $\mathcal X \ominus \mathcal W = \emptyset$: no translate of the
    /// disturbance set fits in the constraints, so no robust invariant set
    /// exists.
    #[error("the disturbance set is too large: X ⊖ W is empty, so no robust invariant set exists")]
    DisturbanceTooLarge,
    /// An iteration produced the empty set: there is no non-empty maximal
    /// invariant set (for the given closed loop, or for any input law).
    #[error(
        "{method} produced an empty set at iteration {iteration}: no non-empty invariant set exists"
    )]
    EmptySet {
        /// The algorithm.
        method: Method,
        /// The iteration whose iterate was empty.
        iteration: usize,
    },
    /// The computation stopped before its convergence test passed; the last
    /// iterate is only an outer bound.
    #[error(
        "{} stopped ({}) after {} iterations without converging; the last iterate is only an outer bound",
        .0.method, .0.termination, .0.iterations
    )]
    NotConverged(Box<OuterBound>),
    /// The seed of the inside-out growth is not robust control invariant in
    /// the constraints: some row of $\mathcal X \cap \mathrm{Pre}(K_0)$ cuts
    /// into $K_0$.
    #[error(
        "the seed is not robust control invariant: row {row} of X ∩ Pre(seed) cuts it by {violation}"
    )]
    SeedNotInvariant {
        /// Row of $\mathcal X \cap \mathrm{Pre}(K_0)$ that is violated most.
        row: usize,
        /// By how much (a distance, rows being normalized).
        violation: f64,
    },
    /// The exact RCI verifier found a facet of $\mathrm{Pre}(C)$ violated by
    /// a point of $C$ that its independent point LP accepts: the computed
    /// $\mathrm{Pre}(C)$ is wrong (numerically), so no verdict is given.
    #[error(
        "verifier disagreement: a facet of Pre(C) is violated by {pre_margin}, but its witness point has slack {point_margin}"
    )]
    VerifierDisagrees {
        /// The facet's margin (negative).
        pre_margin: f64,
        /// The witness point's best slack (non-negative up to rounding).
        point_margin: f64,
    },
    /// An LP of this crate did not reach a reliable answer.
    #[error("LP failed with status {status:?}")]
    Lp {
        /// The LP's final status.
        status: LpStatus,
    },
    /// Rejection sampling found too few points of the outer set in its
    /// bounding box (a set much thinner than its box).
    #[error(
        "Monte Carlo sampling found {found} points of the outer set in {draws} draws of its bounding box"
    )]
    Sampling {
        /// Box points drawn.
        draws: usize,
        /// Of which in the outer set.
        found: usize,
    },
    /// A set operation failed.
    #[error(transparent)]
    Polytope(#[from] polytope::Error),
    /// A support-function evaluation failed.
    #[error(transparent)]
    Support(#[from] SupportError),
}

/// Convenience alias.
pub type Result<T, E = Error> = std::result::Result<T, E>;
