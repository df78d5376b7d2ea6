//! Scenarios, closed-loop simulation, metrics, figures and the `rmpc` command line.

#![deny(missing_docs)]

pub mod cli;
pub mod closed_loop;
mod config;
pub mod error;
pub mod estimator;
pub mod fixtures;
pub mod metrics;
pub mod offline;
pub mod output;
pub mod plant;
pub mod plot;
pub mod scenario;
pub mod simulate;

pub use error::Error;
pub use scenario::{Scenario, ScenarioError};
