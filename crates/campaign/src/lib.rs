//! Campaigns: many closed loops of robust MPC with anytime estimation over a
//! grid of parameters, to say where Algorithm 1 beats every fixed mode.
//!
//! A campaign file ([`spec`], its grid [`grid`]) names a base scenario, a grid (α; each mode's ε
//! or one ε scale; δ; x0 from a list or drawn in a box; the horizon N; the
//! estimator model; seeds) and the controllers to compare: Algorithm 1 with
//! each [`anytime::SelectionRule`] and every fixed mode. [`run()`](run::run) runs it in
//! parallel on rayon's pool: the offline [`anytime::Tables`] (paper eqs.
//! 10–13) are built once per distinct (ε, δ, N) and shared by
//! [`Arc`](std::sync::Arc) by every cell and seed that uses them, through a
//! terminal-set store so that unchanged sets are not recomputed; runs
//! already in the output folder are skipped (resume), and `--shard K/N`
//! runs a deterministic part of the runs, merged by [`merge()`](run::merge).
//! [`table`] writes the tidy table, one row per (run, controller), as CSV
//! and Parquet; [`stats`] gives, per grid cell and rule, the paired (by
//! seed) difference Algorithm 1 − best fixed mode with a Student-t 95 %
//! interval, which [`cells`] writes per cell and rule; [`plot`] (feature
//! `plots`) draws the phase diagram and the mode usage. Each table's
//! columns are declared once ([`columns`]); every error is a
//! [`CampaignError`] ([`error`]).
//!
//! Modules build on each other without a circle: [`error`], [`columns`]
//! and [`stats`] are leaves; [`grid`] ← [`spec`] (the validated
//! [`Campaign`]); [`table`]; [`cells`] (on `spec`, `stats`, `table`) ←
//! [`plot`] ← [`run`](mod@run).
//!
//! Costs are the true closed-loop costs of `sim` (paper Section III-C):
//! $J = \sum_k \ell(x_k, u_k) + \alpha\sum_k \pi(\delta_k)$ on the true states.

#![deny(missing_docs)]

pub mod cells;
pub mod columns;
pub mod error;
pub mod grid;
#[cfg(feature = "plots")]
pub mod plot;
pub mod run;
pub mod spec;
pub mod stats;
pub mod table;

pub use error::CampaignError;
pub use run::{Progress, RunOptions, merge, run};
pub use spec::{Campaign, CampaignSpec};
pub use table::{Row, Status};
