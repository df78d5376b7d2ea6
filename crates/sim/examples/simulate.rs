//! The default job of `rmpc simulate` from Rust: the built-in scenario
//! `paper-scaled-cost` (with its shipped terminal sets), Algorithm 1 and
//! every fixed-mode baseline on one shared build of the offline tables,
//! and the metrics of each controller on the true states.
//!
//! Run with `cargo run --release -p anytime-rmpc-sim --example simulate`.

use std::sync::Arc;

use sim::offline::SetStore;
use sim::simulate::{SimOptions, simulate};
use sim::{Metrics, OfflineOptions, Scenario};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let s = Scenario::builtin("paper-scaled-cost")?;
    let offline = OfflineOptions::default().with_store(Arc::new(SetStore::standard(None)));
    let trace = simulate(&s, &SimOptions::default(), &offline)?;
    let m = Metrics::from(&trace);
    for c in &m.controllers {
        println!(
            "{:<14} total cost {:>12.2}, min state margin {:.4}, infeasible steps {}",
            c.controller.to_string(),
            c.total_cost,
            c.min_state_margin,
            c.infeasible_steps
        );
    }
    Ok(())
}
