//! Scenarios, closed-loop simulation, metrics, outputs and figures for
//! robust MPC with anytime estimation.
//!
//! A [`Scenario`] (TOML, see [`scenario`]) describes a plant, its
//! constraints and the modes $(\delta_i, \varepsilon_i, \pi_i)$ of an anytime
//! estimator. [`Scenario::prepare`] validates it once into an
//! [`Experiment`]; [`Experiment::run`], the one run path of every front,
//! runs the controllers of a [`RunPlan`] (Algorithm 1 of the paper,
//! [`anytime::Controller`], and the fixed-mode baselines) in closed loop on
//! the true plant of eq. (2) with simulated estimation errors
//! ([`estimator`]) and returns a [`Trace`] ([`simulate`](simulate::simulate)
//! does all of it in one call); [`metrics`]
//! turns it into costs on the true states, mode histograms, constraint
//! margins and step times; [`output`] writes `trace.csv` (its columns
//! declared once in [`columns`]) and `summary.json`;
//! [`plot`] (feature `plots`, on by default) draws the paper's Fig. 3–6;
//! [`offline`] reports the per-mode offline data and which sets are empty;
//! [`study`] decides the feasible region of the first problem for a terminal
//! set and a horizon (the feasible-region study, example `feasible_region`).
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
//! assert!(e.to_string().contains("modes[2].eps"));
//! ```
//!
//! Running it (a few seconds with the shipped terminal sets):
//! ```no_run
//! use std::sync::Arc;
//! use sim::{Metrics, RunPlan, Scenario, offline::SetStore};
//! let s = Scenario::builtin("paper-scaled-cost").unwrap();
//! let exp = s.prepare().unwrap();
//! let store = Arc::new(SetStore::standard(None));
//! let tables = Arc::new(exp.build_tables(Some(store), None).unwrap());
//! // Algorithm 1 and every fixed-mode baseline, as `rmpc simulate` runs them.
//! let plan = RunPlan::anytime_and_baselines(exp.modes().len(), true);
//! let trace = exp.run(&tables, &plan).unwrap();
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
pub mod columns;
pub mod error;
pub mod estimator;
pub mod experiment;
pub mod faults;
pub mod fixtures;
pub mod metrics;
pub mod offline;
pub mod output;
pub mod outside_in;
pub mod plan;
pub mod plant;
#[cfg(feature = "plots")]
pub mod plot;
pub mod report;
pub mod scenario;
pub mod simulate;
pub mod store;
pub mod study;
pub mod trace;

pub use artifact::TablesFile;
pub use error::Error;
pub use experiment::Experiment;
pub use metrics::Metrics;
pub use plan::{ControllerSpec, InfeasibleStart, OfflineOptions, RunPlan};
pub use scenario::{Scenario, ScenarioError};
pub use simulate::{SimOptions, simulate};
pub use trace::Trace;
