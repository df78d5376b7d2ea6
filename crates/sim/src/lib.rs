//! Scenarios, closed-loop simulation, metrics, figures and the `rmpc` command line.

#![deny(missing_docs)]

pub mod scenario;

pub use scenario::{Scenario, ScenarioError};
