//! Set algorithms on H-polytopes that go beyond a few LPs: redundancy
//! removal, projection, explicit Minkowski sum and 2-D vertex enumeration.
//! They are methods of [`crate::Polytope`]; this module holds their
//! implementations.

mod minkowski;
mod project;
mod redundancy;
mod vertices;
