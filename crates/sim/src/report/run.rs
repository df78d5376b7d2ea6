//! The text of a closed-loop run: what `rmpc simulate` prints.
//!
//! This module owns [`RunTable`] (the comparison table of a [`Trace`] with
//! its [`Metrics`]: one row per controller with cost, estimation cost,
//! steps per mode, margins to $\mathcal S$ and $\mathcal U$, infeasible
//! steps and step times, then the faults and fallbacks of eq. 15),
//! [`ExclusionText`] (why an excluded mode's offline set is empty) and
//! [`CalibrationText`] (what `Parallelism::Auto` measured and chose).

use crate::Scenario;
use crate::metrics::{FaultCounts, Metrics};
use crate::trace::{SkipReason, Trace};
use mpc::Parallelism;
use std::fmt::{self, Display, Formatter};

/// The comparison table of a run ([`Display`]), as `rmpc simulate` prints
/// it and Python's `str(trace)` returns it.
///
/// # Example
/// ```no_run
/// let s = sim::Scenario::builtin("paper").unwrap();
/// let trace = sim::simulate(&s, &sim::SimOptions::default(), &sim::OfflineOptions::default()).unwrap();
/// let metrics = sim::Metrics::from(&trace);
/// println!("{}", sim::report::RunTable { trace: &trace, metrics: &metrics });
/// ```
#[derive(Debug, Clone, Copy)]
pub struct RunTable<'a> {
    /// The run.
    pub trace: &'a Trace,
    /// Its metrics (`Metrics::from(trace)`).
    pub metrics: &'a Metrics,
}

impl Display for RunTable<'_> {
    fn fmt(&self, f: &mut Formatter<'_>) -> fmt::Result {
        let (trace, m) = (self.trace, self.metrics);
        let s = &trace.scenario;
        writeln!(
            f,
            "scenario {} — {} steps, alpha = {}, seed {}",
            s.name, s.steps, s.alpha, s.seed
        )?;
        for x in &trace.exclusions {
            writeln!(f, "excluded offline: {}", ExclusionText { scenario: s, exclusion: x })?;
        }
        for k in &trace.skipped {
            let why = match (k.reason, k.detail()) {
                (SkipReason::Excluded, _) => "its offline sets are empty".to_owned(),
                (SkipReason::InfeasibleAtStart, Some(d)) => {
                    format!("its problem is infeasible at step 0: {}", d.describe(&s.plant.names()))
                }
                (SkipReason::InfeasibleAtStart, None) => {
                    "its problem is infeasible at step 0".to_owned()
                }
            };
            writeln!(f, "not run: {} ({why})", k.controller)?;
        }
        table(f, m)?;
        faults(f, m)
    }
}

/// Shows −0 as 0 in the table. Margins are already reported against the
/// tolerance (`closed_loop::margin`); only −0 is tidied.
fn tidy(v: f64) -> f64 {
    v + 0.0
}

/// The header and one row per controller.
fn table(f: &mut Formatter<'_>, m: &Metrics) -> fmt::Result {
    writeln!(
        f,
        "{:<14} {:>14} {:>12} {:>14} {:>12} {:>12} {:>10} {:>10} {:>10}",
        "controller",
        "total cost",
        "est. cost",
        "steps/mode",
        "min S marg.",
        "min U marg.",
        "infeasible",
        "med. µs",
        "max µs"
    )?;
    for c in &m.controllers {
        let hist: Vec<String> = c.mode_histogram.iter().map(ToString::to_string).collect();
        writeln!(
            f,
            "{:<14} {:>14.4} {:>12.4} {:>14} {:>12.4} {:>12.4} {:>10} {:>10.0} {:>10.0}",
            c.controller,
            c.total_cost,
            c.estimation_cost,
            hist.join("/"),
            tidy(c.min_state_margin),
            tidy(c.min_input_margin),
            c.infeasible_steps,
            c.step_time_us_p50.unwrap_or(f64::NAN),
            c.step_time_us_max.unwrap_or(f64::NAN)
        )?;
    }
    Ok(())
}

/// One line per controller that met a fault or fell back (eq. 15).
fn faults(f: &mut Formatter<'_>, m: &Metrics) -> fmt::Result {
    for c in &m.controllers {
        let n = c.faults;
        if n == FaultCounts::default() && c.fallbacks == 0 {
            continue;
        }
        write!(
            f,
            "{}: faults missing {} late {} nan {} beyond-eps {} solver-cap {}; \
             fallbacks (eq. 15) {}; held {}",
            c.controller,
            n.missing,
            n.late,
            n.nan,
            n.beyond_eps,
            n.solver_cap,
            c.fallbacks,
            c.held_steps,
        )?;
        if let Some(v) = c.min_state_margin_after_violation {
            write!(
                f,
                "; {} assumption violations (error beyond ε), min S margin after: {v:.4e}",
                c.assumption_violations
            )?;
        }
        writeln!(f)?;
    }
    Ok(())
}

/// One line about a mode excluded offline ([`Display`]): its (δ, ε), the
/// set that is empty and, for a stage set, the rows of its Farkas
/// certificate by meaning.
#[derive(Debug, Clone, Copy)]
pub struct ExclusionText<'a> {
    /// The scenario (its modes and the meaning of its rows).
    pub scenario: &'a Scenario,
    /// The exclusion.
    pub exclusion: &'a anytime::Exclusion,
}

impl Display for ExclusionText<'_> {
    fn fmt(&self, f: &mut Formatter<'_>) -> fmt::Result {
        let (s, x) = (self.scenario, self.exclusion);
        let md = &s.modes[x.mode];
        write!(
            f,
            "mode {} (δ = {}, ε = {}): {} is empty; ",
            x.mode + 1,
            md.delay,
            md.eps,
            x.stage
        )?;
        match (&x.cause, x.stage) {
            (
                mpc::EmptyCause::Conflict(c),
                mpc::EmptyStage::Stage(_) | mpc::EmptyStage::Mixed(_),
            ) => {
                // The rows of Z come first; after them, with mixed rows,
                // those of the rate limits and outputs under u = Kz.
                let rz =
                    s.state_set().map_or(0, |p| p.nrows()) + s.input_set().map_or(0, |p| p.nrows());
                let meaning = |row: usize| match x.stage {
                    mpc::EmptyStage::Mixed(_) if row >= rz => format!(
                        "mixed row {} (a rate limit or an output with feedthrough) under the \
                         terminal gain u = Kz",
                        row - rz + 1
                    ),
                    _ => crate::offline::describe_z_row(s, row),
                };
                let rows: Vec<String> = c
                    .rows
                    .iter()
                    .map(|r| {
                        format!(
                            "row {} ({}; tightened rhs {:.4e}, multiplier {:.3})",
                            r.row,
                            meaning(r.row),
                            r.rhs,
                            r.multiplier
                        )
                    })
                    .collect();
                write!(f, "these rows cannot all be met (by {:.4e}): {}", c.depth, rows.join("; "))
            }
            (cause, _) => write!(f, "{cause}"),
        }
    }
}

/// What [`Parallelism::Auto`] measured and chose ([`Display`]): the line
/// `rmpc simulate --parallel auto` prints on stderr.
#[derive(Debug, Clone, Copy)]
pub struct CalibrationText<'a>(pub &'a anytime::Calibration);

impl Display for CalibrationText<'_> {
    fn fmt(&self, f: &mut Formatter<'_>) -> fmt::Result {
        let c = self.0;
        let us = |d: std::time::Duration| d.as_secs_f64() * 1e6;
        write!(
            f,
            "parallel: auto chose {} (median step of a {}-step nominal loop from x0: {:.1} µs one \
             mode after the other, {:.1} µs on rayon's {} threads)",
            if c.choice == Parallelism::Rayon { "rayon" } else { "sequential" },
            c.steps,
            us(c.sequential),
            us(c.rayon),
            c.threads,
        )
    }
}
