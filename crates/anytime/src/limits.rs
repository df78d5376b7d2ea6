//! Real-time solver limits and their one validation.
//!
//! This module owns [`SolverLimits`]: the iteration cap and the wall-time
//! budget of every QP solve of a [`Controller`](crate::Controller)'s steps.
//! [`SolverLimits::new`] is the one validation of these values for every
//! front (Rust, `sim`'s run plans, the C ABI, Python): a cap is any count
//! (0 included: no solve reaches a verdict, and the step falls back to
//! eq. 15), a budget must be a finite, positive number of seconds that a
//! `Duration` can hold; anything else is [`Error::BadTimeBudget`]. A front
//! that encodes "no limit" by a value of its own (the C ABI's 0) maps it to
//! `None` before calling it.

use std::time::Duration;

use crate::error::{Error, Result};

/// The iteration cap and the wall-time budget of every QP solve (`None`:
/// no limit beyond the backend's default). A solve that hits a limit counts
/// as undecided; see [`Controller::step_into`](crate::Controller::step_into)
/// for the fallback.
///
/// Valid by construction: built by [`SolverLimits::new`] (or
/// [`SolverLimits::NONE`] and [`SolverLimits::with_max_iter`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct SolverLimits {
    max_iter: Option<usize>,
    time_budget: Option<Duration>,
}

impl SolverLimits {
    /// No limit beyond the backend's defaults.
    pub const NONE: SolverLimits = SolverLimits { max_iter: None, time_budget: None };

    /// The limits of an iteration cap and a budget in seconds: the one
    /// validation of every front.
    ///
    /// # Errors
    /// [`Error::BadTimeBudget`] when `time_budget` is not finite, not
    /// positive, or too large for a `Duration`.
    ///
    /// # Example
    /// ```
    /// use anytime::SolverLimits;
    /// let l = SolverLimits::new(Some(50), Some(1e-3)).unwrap();
    /// assert_eq!(l.max_iter(), Some(50));
    /// assert!(SolverLimits::new(None, Some(0.0)).is_err());
    /// assert!(SolverLimits::new(None, Some(-1.0)).is_err());
    /// ```
    pub fn new(max_iter: Option<usize>, time_budget: Option<f64>) -> Result<SolverLimits> {
        let time_budget = match time_budget {
            None => None,
            Some(s) if s.is_finite() && s > 0.0 => Some(
                Duration::try_from_secs_f64(s).map_err(|_| Error::BadTimeBudget { seconds: s })?,
            ),
            Some(s) => return Err(Error::BadTimeBudget { seconds: s }),
        };
        Ok(SolverLimits { max_iter, time_budget })
    }

    /// With an iteration cap (any count: 0 lets no solve reach a verdict).
    #[must_use]
    pub fn with_max_iter(mut self, max_iter: usize) -> SolverLimits {
        self.max_iter = Some(max_iter);
        self
    }

    /// The iteration cap.
    pub fn max_iter(&self) -> Option<usize> {
        self.max_iter
    }

    /// The wall-time budget of one solve.
    pub fn time_budget(&self) -> Option<Duration> {
        self.time_budget
    }

    /// Whether no limit is set.
    pub fn is_none(&self) -> bool {
        self.max_iter.is_none() && self.time_budget.is_none()
    }
}

#[cfg(test)]
mod tests;
