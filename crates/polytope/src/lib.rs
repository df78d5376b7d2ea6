//! Sets for robust MPC: H-polytopes with normalized rows and a support-function
//! set algebra.
//!
//! Everything the robust MPC of Nghiem, Pant and Mangharam ("Robust Model
//! Predictive Control with Anytime Estimation") does with sets is built from
//! this crate: constraint tightening by Pontryagin differences (paper eq. 10,
//! 12 and Section VI-A), invariant-set recursions (eq. 13) and the polytopes
//! that become the QP's inequality rows. It knows nothing about control.
//!
//! # Example
//! ```
//! use faer::col;
//! use polytope::{Ball, Norm, Polytope, Support, Tol};
//! // Z = [-1, 1]², tightened by an ∞-norm error ball of radius 0.25.
//! let z = Polytope::from_bounds(col![-1.0, -1.0].as_ref(), col![1.0, 1.0].as_ref()).unwrap();
//! let e = Ball::centered(Norm::Inf, 2, 0.25).unwrap();
//! let tight = z.pontryagin_difference(&e).unwrap();
//! let expect = Polytope::from_bounds(col![-0.75, -0.75].as_ref(), col![0.75, 0.75].as_ref()).unwrap();
//! assert!(tight.approx_eq(&expect, Tol::DEFAULT).unwrap());
//! ```
//!
//! # Design
//! Sets that are only ever used through their support function (error balls,
//! disturbance sets, their linear images and sums) stay lazy
//! ([`LinearMap`], [`MinkowskiSum`], [`SumOf`]); only the sets that become
//! constraints are H-polytopes. All LPs go through [`lp`], whose outcomes
//! are typed values: a certified dense simplex (the LP core in
//! `ops::simplex`, with a Farkas certificate for infeasible LPs and a ray
//! for unbounded ones), and clarabel only as a counted fallback when no
//! certificate can be produced ([`lp::stats`]). Every decision predicate
//! takes a [`Tol`] explicitly; set predicates treat `Tol::abs` as a distance
//! that does not depend on the magnitude of the data ([`tol`]).
//!
//! # Features
//! - `proptest`: exposes the module `strategies`, proptest strategies for random
//!   bounded polytopes and directions, for downstream property tests.

#![deny(missing_docs)]

pub mod blocks;
pub mod error;
mod kernel;
pub mod lazy;
pub mod lp;
pub mod ops;
mod polytope;
pub mod serde_faer;
pub mod support;
pub mod tol;

#[cfg(feature = "proptest")]
pub mod strategies;

pub use error::{Error, Result, SupportError};
pub use lazy::{LinearMap, MinkowskiSum, SumOf};
pub use lp::{LpSolution, LpStatus};
pub use polytope::{ChebyshevBall, Polytope};
pub use support::{Ball, Hyperrectangle, Norm, Point, Support, VPolytope};
pub use tol::Tol;
