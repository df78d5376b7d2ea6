//! Closed-loop metrics of a [`Trace`].
//!
//! This module owns what is reported per controller: the cost
//! $J = \sum_k \ell(x_k, u_k) + \alpha\,\pi(\delta_k)$ (paper Section III-C,
//! weighted as in Algorithm 1, line 7) measured on the *true* states, its two
//! parts, the histogram of modes in force, the minimum constraint margins in
//! $\mathcal S$ and $\mathcal U$ (signed distances; negative means a
//! violation), the number of infeasible steps, the faults injected and the
//! fallbacks of eq. (15) they caused, and the controller's step times
//! (median, 99th percentile and maximum).

use serde::{Deserialize, Serialize};

use crate::closed_loop::Run;
use crate::trace::Trace;

/// The metrics of one controller's run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerMetrics {
    /// `anytime` or `fixed-mode-<i>` (1-based).
    pub controller: String,
    /// `control_cost + estimation_cost`.
    pub total_cost: f64,
    /// $\sum_k \ell(x_k, u_k)$ on the true states.
    pub control_cost: f64,
    /// $\alpha \sum_k \pi(\delta_k)$.
    pub estimation_cost: f64,
    /// Steps spent in each mode (index 0 is mode 1).
    pub mode_histogram: Vec<usize>,
    /// Number of distinct modes in force.
    pub modes_used: usize,
    /// Number of mode changes.
    pub mode_switches: usize,
    /// Smallest margin of $x_k$ in $\mathcal S$, $k = 0, \dots, K$.
    pub min_state_margin: f64,
    /// Smallest margin of $u_k$ in $\mathcal U$.
    pub min_input_margin: f64,
    /// Steps at which every mode's problem was decided infeasible
    /// ([`is_infeasible`](crate::closed_loop::is_infeasible); the input was
    /// held). After a feasible start, Theorem 2 says there are none unless
    /// its assumptions were violated.
    pub infeasible_steps: usize,
    /// Steps at which the controller applied the shifted plan of eq. (15)
    /// (no usable estimate, or no solve reached a verdict).
    pub fallbacks: usize,
    /// Steps at which a fault left no input and no plan to follow (no usable
    /// estimate, or no solve reached a verdict: [`Held`](crate::closed_loop::Held));
    /// the input was held. Not infeasible steps.
    pub held_steps: usize,
    /// Faults injected by the scenario's `[faults]` table, per kind.
    pub faults: FaultCounts,
    /// Steps whose estimate was delivered with an error beyond ε (the
    /// `beyond_eps` fault): violations of the assumption of Theorem 2,
    /// which the controller cannot detect.
    pub assumption_violations: usize,
    /// The smallest margin in $\mathcal S$ of the states after the first
    /// assumption violation (`None` without one): what the violation cost.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min_state_margin_after_violation: Option<f64>,
    /// Median controller step time (µs); omitted in fixtures.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub step_time_us_p50: Option<f64>,
    /// 99th percentile (nearest rank) of the controller step time (µs);
    /// omitted in fixtures.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub step_time_us_p99: Option<f64>,
    /// Largest controller step time (µs); omitted in fixtures.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub step_time_us_max: Option<f64>,
    /// Median (nearest rank) of the per-step QP iterations (summed over the modes of a
    /// step); omitted in fixtures with the timings it explains.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub qp_iterations_p50: Option<u32>,
    /// 99th percentile (nearest rank) of the per-step QP iterations; omitted
    /// in fixtures.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub qp_iterations_p99: Option<u32>,
    /// Largest per-step QP iterations; omitted in fixtures.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub qp_iterations_max: Option<u32>,
}

/// Faults injected into one run, per kind (see [`crate::faults`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FaultCounts {
    /// Steps without an estimate.
    pub missing: usize,
    /// Steps with a late estimate.
    pub late: usize,
    /// Steps with a NaN estimate.
    pub nan: usize,
    /// Steps with an error beyond ε.
    pub beyond_eps: usize,
    /// Steps with capped solves.
    pub solver_cap: usize,
}

/// Metrics of every controller of a trace.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Metrics {
    /// Scenario name.
    pub scenario: String,
    /// Steps per run.
    pub steps: usize,
    /// One entry per controller, Algorithm 1 first.
    pub controllers: Vec<ControllerMetrics>,
}

impl ControllerMetrics {
    /// The metrics of `run` with `modes` modes.
    pub fn of_run(run: &Run, modes: usize) -> Self {
        let mut hist = vec![0usize; modes];
        let mut control = 0.0;
        let mut est = 0.0;
        let mut min_s = run.final_state_margin;
        let mut min_u = f64::INFINITY;
        let mut infeasible = 0;
        let mut held = 0;
        let mut fallbacks = 0;
        let mut faults = FaultCounts::default();
        let mut violations = 0;
        let mut after: Option<f64> = None;
        let mut switches = 0;
        for (i, r) in run.records.iter().enumerate() {
            if r.mode < modes {
                hist[r.mode] += 1;
            }
            control += r.stage_cost;
            est += r.estimation_cost;
            // NaN-propagating minimum: a non-finite margin must not vanish.
            min_s = nan_min(min_s, r.state_margin);
            min_u = nan_min(min_u, r.input_margin);
            let no_estimate = r.estimate_fault.is_some();
            infeasible += usize::from(!r.feasible && r.held.is_none());
            held += usize::from(!r.feasible && r.held.is_some());
            fallbacks += usize::from(r.fallback);
            let f = r.faults;
            faults.missing += usize::from(f.missing);
            faults.late += usize::from(f.late);
            faults.nan += usize::from(f.nan);
            faults.beyond_eps += usize::from(f.beyond_eps);
            faults.solver_cap += usize::from(f.solver_cap);
            // The state of step k is the consequence of earlier violations.
            if let Some(a) = after {
                after = Some(nan_min(a, r.state_margin));
            }
            if f.beyond_eps && !no_estimate {
                violations += 1;
                after.get_or_insert(f64::INFINITY);
            }
            if i > 0 && run.records[i - 1].mode != r.mode {
                switches += 1;
            }
        }
        let mut times: Vec<f64> =
            run.records.iter().map(|r| r.step_time.as_secs_f64() * 1e6).collect();
        times.sort_by(f64::total_cmp);
        let median = if times.is_empty() {
            None
        } else if times.len() % 2 == 1 {
            Some(times[times.len() / 2])
        } else {
            Some(0.5 * (times[times.len() / 2 - 1] + times[times.len() / 2]))
        };
        let p99 = nearest_rank(&times, 99);
        let mut iters: Vec<u32> = run.records.iter().map(|r| r.qp_iterations).collect();
        iters.sort_unstable();
        let after = after.map(|a| nan_min(a, run.final_state_margin));
        ControllerMetrics {
            controller: run.controller.to_string(),
            total_cost: control + est,
            control_cost: control,
            estimation_cost: est,
            modes_used: hist.iter().filter(|&&c| c > 0).count(),
            mode_histogram: hist,
            mode_switches: switches,
            min_state_margin: min_s,
            min_input_margin: min_u,
            infeasible_steps: infeasible,
            fallbacks,
            held_steps: held,
            faults,
            assumption_violations: violations,
            min_state_margin_after_violation: after,
            step_time_us_p50: median,
            step_time_us_p99: p99,
            step_time_us_max: times.last().copied(),
            qp_iterations_p50: nearest_rank(&iters, 50),
            qp_iterations_p99: nearest_rank(&iters, 99),
            qp_iterations_max: iters.last().copied(),
        }
    }
}

impl Metrics {
    /// The same metrics without timings and the iteration counts that
    /// explain them (deterministic across machines, for fixtures: the
    /// iteration counts may differ in the last bits of a SIMD kernel).
    #[must_use]
    pub fn without_timings(mut self) -> Self {
        for c in &mut self.controllers {
            c.step_time_us_p50 = None;
            c.step_time_us_p99 = None;
            c.step_time_us_max = None;
            c.qp_iterations_p50 = None;
            c.qp_iterations_p99 = None;
            c.qp_iterations_max = None;
        }
        self
    }

    /// The entry of a controller by name.
    pub fn get(&self, controller: &str) -> Option<&ControllerMetrics> {
        self.controllers.iter().find(|c| c.controller == controller)
    }
}

impl From<&Trace> for Metrics {
    fn from(t: &Trace) -> Self {
        Metrics {
            scenario: t.scenario.name.clone(),
            steps: t.scenario.steps,
            controllers: t
                .runs
                .iter()
                .map(|r| ControllerMetrics::of_run(r, t.scenario.modes.len()))
                .collect(),
        }
    }
}

#[cfg(test)]
mod tests;

/// The minimum of `a` and `b`, NaN if either is NaN (`f64::min` would drop it).
fn nan_min(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() { f64::NAN } else { a.min(b) }
}

/// The `q`-th percentile (0–100) of `sorted` (ascending) by nearest rank:
/// the smallest value with at least `q` % of the values at or below it
/// (`None` when empty). The percentiles of [`ControllerMetrics`].
///
/// ```
/// assert_eq!(sim::metrics::nearest_rank(&[1, 2, 3, 4], 50), Some(2));
/// assert_eq!(sim::metrics::nearest_rank::<u32>(&[], 99), None);
/// ```
pub fn nearest_rank<T: Copy>(sorted: &[T], q: usize) -> Option<T> {
    (!sorted.is_empty()).then(|| sorted[(sorted.len() * q).div_ceil(100).max(1) - 1])
}
