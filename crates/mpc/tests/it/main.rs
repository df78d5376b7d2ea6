//! Public-API tests of the `mpc` crate.

mod common;
mod discretize;
mod modes;
mod qp;
mod recursive;
