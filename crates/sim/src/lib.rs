//! Scenarios, closed-loop simulation, metrics, outputs and figures for
//! robust MPC with anytime estimation.
//!
//! A [`Scenario`] (TOML, see [`scenario`]) describes a plant, its
//! constraints and the modes $(\delta_i, \varepsilon_i, \pi_i)$ of an anytime
//! estimator. [`simulate`](simulate::simulate) builds Algorithm 1 of the paper
//! ([`anytime::Controller`]) and the fixed-mode baselines, runs them in closed
//! loop on the true plant of eq. (2) with simulated estimation errors
//! ([`estimator`]), and returns a [`Trace`]; [`metrics`]
//! turns it into costs on the true states, mode histograms, constraint
//! margins and step times; [`output`] writes `trace.csv` and `summary.json`;
//! [`plot`] (feature `plots`, on by default) draws the paper's Fig. 3–6;
//! [`offline`] reports the per-mode offline data and which sets are empty.
//! The `rmpc` command line is the crate `anytime-rmpc-cli` (`crates/cli`).
//!
//! # Example
//! ```
//! use sim::Scenario;
//! let s = Scenario::builtin("paper-scaled-cost").unwrap();
//! assert_eq!((s.modes.len(), s.alpha, s.horizon), (3, 100.0, 50));
//! // Every field is validated, and errors name the field.
//! let bad = Scenario::builtin_toml("paper-scaled").unwrap().replacen("eps = 0.005", "eps = -1.0", 1);
//! let e = Scenario::from_toml_str(&bad).unwrap_err();
//! assert!(e.to_string().contains("modes[1].eps"));
//! ```
//!
//! Running it (a few seconds with the shipped terminal sets):
//! ```no_run
//! use std::sync::Arc;
//! use sim::{Metrics, Scenario, offline::SetStore, simulate::{SimOptions, simulate}};
//! let s = Scenario::builtin("paper-scaled-cost").unwrap();
//! let opts = SimOptions::default().with_store(Arc::new(SetStore::standard(None)));
//! let trace = simulate(&s, &opts).unwrap();
//! let m = Metrics::from(&trace);
//! println!("{:?}", m.get("anytime").map(|c| c.total_cost));
//! ```
//!
//! # Design
//! The closed loop is written against a small [`Policy`](closed_loop::Policy)
//! trait, so that the loop, the metrics and the outputs are tested with
//! simple controllers independently of the MPC stack, and Algorithm 1 and a
//! fixed-mode controller are just two implementations. Estimation errors are
//! drawn normalized ($\|\tilde e_k\| \le 1$) and scaled by $\varepsilon_k$, so
//! every controller of a run sees the same random stream whatever modes it
//! picks. Costs are measured on the true states, never on estimates.

#![deny(missing_docs)]

pub mod artifact;
pub mod closed_loop;
pub mod error;
pub mod estimator;
pub mod experiment;
pub mod faults;
pub mod fixtures;
pub mod metrics;
pub mod offline;
pub mod output;
pub mod plant;
#[cfg(feature = "plots")]
pub mod plot;
pub mod scenario;
pub mod simulate;
pub mod store;

pub use artifact::TablesFile;
pub use error::Error;
pub use experiment::{ControllerSpec, Experiment};
pub use metrics::Metrics;
pub use scenario::{Scenario, ScenarioError};
pub use simulate::{SimOptions, Trace, simulate};
