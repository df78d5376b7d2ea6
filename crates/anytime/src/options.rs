//! The options of a [`Controller`](crate::Controller): [`ControllerOptions`]
//! and the QP [`Backend`] of every mode pair.

use faer::Col;
use mpc::{DualSettings, QpForm};

use crate::selection::SelectionRule;
use mpc::Parallelism;

/// Which QP solver a [`Controller`](crate::Controller) uses for every mode pair.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Backend {
    /// The dense dual active-set solver (`mpc::DualActiveSet`), warm-started
    /// from the previous working set of the same pair; its settings carry the
    /// real-time controls (iteration cap, time budget per solve).
    DualActiveSet(DualSettings),
    /// clarabel's interior-point method.
    Clarabel {
        /// Condensed or explicit-state form.
        form: QpForm,
        /// Gap and feasibility tolerance (`None`: clarabel's defaults).
        tol: Option<f64>,
    },
}

impl Default for Backend {
    fn default() -> Self {
        Backend::DualActiveSet(DualSettings::default())
    }
}

/// Options of a [`Controller`](crate::Controller) built on shared [`Tables`](crate::Tables).
///
/// `#[non_exhaustive]`: start from [`ControllerOptions::default`] and set
/// fields (or use the `with_*` methods), so that a field added later does
/// not break your code.
///
/// The per-mode solves of a step run [`Parallelism::Sequential`] by
/// default: with the dual active-set backend one solve takes microseconds,
/// less than handing work to rayon's pool costs (on the case study one
/// 3-mode step measured 30 µs sequential and 54 µs on rayon on a 2-core
/// machine; see the `online` benchmark of `sim`). Rayon pays off with long
/// horizons and many modes (the `anytime` benchmark's matrix);
/// [`Parallelism::Auto`] measures which is faster for the tables at hand.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct ControllerOptions {
    /// α ≥ 0, the weight of the estimation cost π(δ) in the mode choice
    /// $J^\star + \alpha\pi(\delta)$ (also in the reported totals of a
    /// fixed-mode controller, so that totals mean the same for every controller).
    pub alpha: f64,
    /// The mode in force at the first step, 0-based (Algorithm 1, line 2).
    pub initial_mode: usize,
    /// $u_{-1}$ (`None`: zero).
    pub u_prev: Option<Col<f64>>,
    /// The QP solver of every pair.
    pub backend: Backend,
    /// How a step solves its per-mode problems.
    pub parallelism: Parallelism,
    /// How the solved modes are ranked (default: the paper's
    /// $J^\star + \alpha\pi(\delta)$; see [`SelectionRule`]).
    pub selection: SelectionRule,
}

impl Default for ControllerOptions {
    fn default() -> Self {
        ControllerOptions {
            alpha: 0.0,
            initial_mode: 0,
            u_prev: None,
            backend: Backend::default(),
            parallelism: Parallelism::Sequential,
            selection: SelectionRule::Paper,
        }
    }
}

impl ControllerOptions {
    /// With α.
    #[must_use]
    pub fn with_alpha(mut self, alpha: f64) -> Self {
        self.alpha = alpha;
        self
    }
    /// With the initial mode (0-based).
    #[must_use]
    pub fn with_initial_mode(mut self, mode: usize) -> Self {
        self.initial_mode = mode;
        self
    }
    /// With $u_{-1}$.
    #[must_use]
    pub fn with_u_prev(mut self, u_prev: Col<f64>) -> Self {
        self.u_prev = Some(u_prev);
        self
    }
    /// With a QP backend.
    #[must_use]
    pub fn with_backend(mut self, backend: Backend) -> Self {
        self.backend = backend;
        self
    }
    /// With a parallelism of the per-mode solves.
    #[must_use]
    pub fn with_parallelism(mut self, parallelism: Parallelism) -> Self {
        self.parallelism = parallelism;
        self
    }
    /// With a mode-selection rule.
    #[must_use]
    pub fn with_selection(mut self, selection: SelectionRule) -> Self {
        self.selection = selection;
        self
    }
}
