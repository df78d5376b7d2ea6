//! Scenarios, closed-loop simulation, metrics, figures and the `rmpc` command line.

#![deny(missing_docs)]

pub mod estimator;
pub mod plant;
pub mod scenario;

pub use scenario::{Scenario, ScenarioError};
