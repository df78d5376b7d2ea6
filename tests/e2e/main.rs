//! End-to-end tests over the whole stack: scenario → offline sets →
//! Algorithm 1 in closed loop on the true plant → metrics and files.
//!
//! - `theorem2`: the closed loop of Algorithm 1 and of every fixed mode meets
//!   $\mathcal S$ and $\mathcal U$ at every step with the true states and is
//!   never infeasible, for several seeds and for worst-case vertex errors
//!   (paper Theorems 1 and 2).
//! - `export`: `rmpc sets --json` carries the models, gains and terminal
//!   sets equal to the controller's tables.
//! - `fixtures`: the golden files of `tests/fixtures` and the shipped
//!   terminal sets are current, and each shipped set verifies as invariant.
//! - `fuzz`: a proptest harness drives the scenario parser and validator
//!   and the replay reader with mutated and random inputs, never a panic.
//! - `modelling`: a discrete-time plant decides as its continuous original.
//! - `paper`: the `paper` scenario reports its empty sets instead of failing.
//! - `errors`: bad scenario files give the documented errors, through the
//!   library and the command line.
//! - `realtime`: the dual active-set backend agrees with clarabel on every
//!   step of whole closed loops of the case study.
//! - `reliability`: an infeasible start is an error unless asked for,
//!   outputs are written whole or the run fails, estimator and solver
//!   faults are detected, survived and counted.
//! - `tidy`: no I/O or printing below `sim`; `rust-version` covers the
//!   locked dependencies.

mod architecture;
mod common;
mod error_sets;
mod errors;
mod export;
mod fixtures;
mod fuzz;
mod modelling;
mod paper;
mod realtime;
mod reliability;
mod theorem2;
mod tidy;
