//! Set algorithms on H-polytopes that go beyond a few LPs: redundancy
//! removal (Clarkson), projection (Fourier–Motzkin with Chernikov pruning),
//! explicit Minkowski sum, Cartesian products and 2-D vertex enumeration.
//!
//! They are methods of [`crate::Polytope`]; this module holds their
//! implementations and the crate's LP core: the dense vertex simplex
//! (`simplex`) that Clarkson's many tiny LPs run on, and the certified LP
//! solver over it (`lp_core`) that [`crate::lp::LpSolver`] runs on.

mod adjacency;
pub(crate) mod lp_core;
mod minkowski;
mod product;
mod project;
mod redundancy;
mod shadow;
pub(crate) mod simplex;
mod vertices;

pub use adjacency::{FacetGraph, Insertion};
pub use shadow::{Shadow, ShadowInsertion};
