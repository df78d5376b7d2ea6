//! How a step solves its per-mode problems: one after the other, on rayon's
//! pool, or whichever of the two a measurement on these tables found faster.
//!
//! This module owns [`Calibration`], what resolves [`Parallelism::Auto`]
//! (the one `Parallelism` of the workspace, `invariant`'s, re-exported). The mode solves of
//! one step (Algorithm 1, lines 4–8) are independent, and each writes only
//! its own pair's workspace, so every choice gives the same decisions bit
//! for bit: the choice is one of wall time only. Rayon pays when a solve
//! costs much more than handing it to the pool (long horizons, many modes);
//! for a few small QPs the hand-off costs more than it saves, which is why
//! [`Parallelism::Auto`] measures instead of guessing.

use mpc::Parallelism;
use std::time::Duration;

/// What [`Controller::calibrate`](crate::Controller::calibrate) measured:
/// median wall times of the same step solved sequentially and on rayon, in
/// interleaved pairs, and the faster one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Calibration {
    /// Median step, sequential.
    pub sequential: Duration,
    /// Median step, on rayon's pool.
    pub rayon: Duration,
    /// The number of steps timed each way.
    pub steps: usize,
    /// The threads of rayon's pool (1 when no step has more than one
    /// problem to solve: a fixed-mode controller, or a single mode).
    pub threads: usize,
    /// [`Parallelism::Sequential`] or [`Parallelism::Rayon`]: rayon only when
    /// its median is at least [`RAYON_MARGIN`] below the sequential one (and
    /// the pool has more than one thread), so that noise does not pick it.
    pub choice: Parallelism,
}

/// The share of the sequential median a rayon step must save to be chosen
/// (5 %).
pub const RAYON_MARGIN: f64 = 0.05;

impl Calibration {
    /// The choice for two medians with a pool of `threads`.
    pub(crate) fn new(sequential: Duration, rayon: Duration, steps: usize, threads: usize) -> Self {
        let pays =
            threads > 1 && rayon.as_secs_f64() <= (1.0 - RAYON_MARGIN) * sequential.as_secs_f64();
        Calibration {
            sequential,
            rayon,
            steps,
            threads,
            choice: if pays { Parallelism::Rayon } else { Parallelism::Sequential },
        }
    }

    /// Sequential over rayon median (above 1: rayon is faster).
    pub fn speedup(&self) -> f64 {
        self.sequential.as_secs_f64() / self.rayon.as_secs_f64().max(f64::MIN_POSITIVE)
    }
}

/// The median of `v` (sorted in place); zero for an empty slice.
pub(crate) fn median(v: &mut [Duration]) -> Duration {
    v.sort_unstable();
    v.get(v.len() / 2).copied().unwrap_or_default()
}

#[cfg(test)]
mod tests;
