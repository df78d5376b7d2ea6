//! The terminal-set methods: what is asked ([`TerminalChoice`] and the
//! [`TerminalOptions`] of the recursions) and how a set was obtained
//! ([`TerminalMethod`]).
//!
//! A leaf: the errors and diagnostics of the crate name a method without
//! depending on the computation of [`crate::terminal`].

use polytope::Polytope;
use std::time::Duration;

/// Which terminal set to compute.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[non_exhaustive]
pub enum TerminalChoice {
    /// The maximal RCI set by the outside-in recursion $\Omega \leftarrow
    /// \Omega \cap \mathrm{Pre}(\Omega)$ (paper Section VI-B). When it does not
    /// converge within `max_iter`, fall back to [`TerminalChoice::InsideOutGrowth`]
    /// if `fallback` is set, else fail with
    /// [`crate::Error::TerminalNotConverged`]. A non-converged outside-in
    /// iterate is never used.
    MaxRci {
        /// Fall back to inside-out growth on non-convergence.
        fallback: bool,
    },
    /// Inside-out growth $K \leftarrow \mathcal Z_N \cap \mathrm{Pre}(K)$ from
    /// the maximal RPI set of the LQR closed loop; every iterate is RCI.
    InsideOutGrowth,
    /// The maximal RPI set of $z^+ = (\hat A + \hat B K) z + L_N\hat F\hat w$
    /// (Gilbert–Tan), which is RCI with $\kappa(z) = K z$.
    MaxRpiLqr,
    /// A set supplied by the caller, who asserts it is RCI; it is checked by
    /// the verifier when `verify` is set.
    Given(Polytope),
}

impl Default for TerminalChoice {
    fn default() -> Self {
        TerminalChoice::MaxRci { fallback: true }
    }
}

/// Options of the terminal-set computation.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TerminalOptions {
    /// The method.
    pub choice: TerminalChoice,
    /// Iteration cap of the outside-in RCI recursion.
    pub max_iter: usize,
    /// Iteration cap of the Gilbert–Tan RPI recursion (the case study needs
    /// 150–175 steps).
    pub rpi_max_iter: usize,
    /// Iteration cap of the inside-out growth; 0 means "use the LQR RPI set
    /// itself" wherever growth would run (the fallback of
    /// [`TerminalChoice::MaxRci`] and [`TerminalChoice::InsideOutGrowth`]).
    pub growth_iter: usize,
    /// Run the invariance verifier on the result and record its worst margin.
    pub verify: bool,
    /// Wall-clock budget of each invariant-set recursion (checked between
    /// iterations); an outside-in run stopped by it counts as not converged.
    pub time_budget: Option<Duration>,
}

impl Default for TerminalOptions {
    fn default() -> Self {
        TerminalOptions {
            choice: TerminalChoice::default(),
            max_iter: 50,
            rpi_max_iter: 1000,
            growth_iter: 0,
            verify: true,
            time_budget: None,
        }
    }
}

/// How a terminal set was obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[non_exhaustive]
pub enum TerminalMethod {
    /// Converged outside-in maximal RCI set.
    MaxRci,
    /// Inside-out growth from the LQR RPI set; `converged` when the growth
    /// reached a fixed point (then it is the maximal RCI set containing the seed).
    InsideOutGrowth {
        /// Whether the growth reached a fixed point.
        converged: bool,
    },
    /// The maximal RPI set of the LQR closed loop.
    MaxRpiLqr,
    /// Supplied by the caller.
    Given,
}
