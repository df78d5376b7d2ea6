//! Shared helpers.

use std::sync::Arc;

use sim::offline::SetStore;
use sim::simulate::{SimOptions, simulate};
use sim::{OfflineOptions, Scenario, Trace};

/// Every baseline, as `rmpc simulate` runs them.
pub fn options() -> SimOptions {
    SimOptions::default().with_baselines(true)
}

/// The shipped terminal sets (no user cache).
pub fn offline() -> OfflineOptions {
    OfflineOptions::default().with_store(Arc::new(SetStore::standard(None)))
}

/// Runs `s` with every baseline.
#[track_caller]
pub fn run(s: &Scenario) -> Trace {
    match simulate(s, &options(), &offline()) {
        Ok(t) => t,
        Err(e) => panic!("simulate({}) failed: {e}", s.name),
    }
}
