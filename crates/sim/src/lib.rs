//! Scenarios, closed-loop simulation, metrics, figures and the `rmpc` command line.

#![deny(missing_docs)]

pub mod closed_loop;
pub mod estimator;
pub mod metrics;
pub mod output;
pub mod plant;
pub mod plot;
pub mod scenario;
pub mod simulate;

pub use scenario::{Scenario, ScenarioError};
