//! Figures of a closed-loop trace, PNG and SVG, for any plant.
//!
//! This module owns the figures of `rmpc simulate` and what they are drawn
//! from: [`Labels`] (names and units of the states and inputs, the pair of
//! states of the phase plot) and [`Sets`] (S, U and the terminal sets). The
//! figures, every controller of the trace in each, one colour per series
//! that is the same in every figure:
//!
//! - [`trajectory`]: the phase plot of a pair of states (default x₁/x₂) of
//!   every controller, Algorithm 1's estimates as dots, over the slices of S
//!   and of each mode's terminal set at the other coordinates = 0 (Fig. 3);
//! - [`states`]: one panel per state over time, every controller, Algorithm
//!   1's estimates, and dashed lines at the bounds S puts on that state alone
//!   (Fig. 4);
//! - [`inputs`]: one panel per input over time (held over each step), every
//!   controller, dashed lines at the bounds of U (Fig. 5);
//! - [`modes`]: the mode in force per step under Algorithm 1, integer ticks
//!   (Fig. 6).
//!
//! [`all`] writes every figure in both formats. The legend has its own strip
//! right of the panels and never covers data; PNG and SVG are drawn by the
//! same code at the same size, the PNG's by [`Raster`], which corrects
//! plotters' bitmap text (a full stop above the baseline) and thick lines
//! (spikes at sharp turns). Numbers on the axes print with a full stop and as
//! many decimals as the tick step needs.
//!
//! Text is drawn with DejaVu Sans, embedded in the crate
//! (`data/fonts/DejaVuSans.ttf`, Bitstream Vera licence in
//! `data/fonts/LICENSE-DejaVu.txt`) and rendered by plotters' pure-Rust
//! `ab_glyph` path, so figures need no system font and no C library. Should
//! text still fail to draw, the figure is redrawn without any text (no
//! caption, labels or legend) rather than failing; [`Rendered::text`] says
//! which happened.

use std::path::{Path, PathBuf};

use crate::trace::Trace;

mod chart;
mod feasible;
mod figures;
pub mod raster;
mod sets;
pub mod style;

pub use feasible::FeasibleSlice;
pub use figures::{inputs, modes, states, trajectory};
pub use raster::Raster;
pub use sets::{Sets, coordinate_bounds, safe_polygon, slice_polygon};

/// Failure to draw or write a figure.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PlotError {
    /// The drawing backend failed (even without text).
    #[error("{}: cannot draw the figure", path.display())]
    Draw {
        /// The file.
        path: PathBuf,
        /// The backend's error.
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// The folder could not be created.
    #[error("cannot create {}", path.display())]
    Io {
        /// The folder.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The trace has no run of Algorithm 1 to plot.
    #[error("the trace has no run of Algorithm 1")]
    NoAnytimeRun,
    /// The phase plot's pair of states is not two different states of the
    /// plant (0-based indices; a plant with one state has no phase plot).
    #[error("no phase plot of states ({}, {}) for a plant with {states} state(s)", .pair.0 + 1, .pair.1 + 1)]
    PhasePair {
        /// The pair asked for (0-based).
        pair: (usize, usize),
        /// The number of states.
        states: usize,
    },
}

/// A written figure.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Rendered {
    /// The file.
    pub path: PathBuf,
    /// Whether text (caption, labels, legend) was drawn.
    pub text: bool,
}

/// The names the figures give the states and inputs, their units
/// ([`mpc::Names`]: a missing name is `x1`…`xn`, `u1`…`um`, a missing or
/// empty unit is none), and the pair of states of the phase plot.
/// [`Labels::from_scenario`] takes the scenario's `[plant]` names.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Labels {
    /// Names and units of the states and inputs.
    pub names: mpc::Names,
    /// The states of the phase plot (0-based; `None`: the first two).
    pub phase: Option<(usize, usize)>,
}

impl Labels {
    /// The labels of a scenario: its `[plant]` names and units, the first
    /// two states in the phase plot.
    pub fn from_scenario(s: &crate::scenario::Scenario) -> Self {
        Labels { names: s.plant.names(), phase: None }
    }

    /// The name of state `i` (0-based).
    pub fn state_name(&self, i: usize) -> String {
        self.names.state(i)
    }

    /// The name of input `i` (0-based).
    pub fn input_name(&self, i: usize) -> String {
        self.names.input(i)
    }

    /// The axis text of state `i`: its name and unit (`theta (rad)`).
    pub fn state_axis(&self, i: usize) -> String {
        self.names.state_axis(i)
    }

    /// The axis text of input `i`: its name and unit.
    pub fn input_axis(&self, i: usize) -> String {
        self.names.input_axis(i)
    }

    /// The phase plot's pair for a plant of `n` states: `phase`, or the
    /// first two states.
    ///
    /// # Errors
    /// [`PlotError::PhasePair`] when the pair is not two different states.
    pub fn phase_pair(&self, n: usize) -> Result<(usize, usize), PlotError> {
        let pair = self.phase.unwrap_or((0, 1));
        if pair.0 < n && pair.1 < n && pair.0 != pair.1 {
            Ok(pair)
        } else {
            Err(PlotError::PhasePair { pair, states: n })
        }
    }
}

/// DejaVu Sans (Bitstream Vera licence, see `data/fonts/LICENSE-DejaVu.txt`).
static FONT: &[u8] = include_bytes!("../data/fonts/DejaVuSans.ttf");

/// Registers [`FONT`] as plotters' `sans-serif` family, once per process;
/// whether that succeeded.
fn font_registered() -> bool {
    static DONE: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *DONE.get_or_init(|| {
        plotters::style::register_font("sans-serif", plotters::style::FontStyle::Normal, FONT)
            .is_ok()
    })
}

/// Registers the embedded DejaVu Sans as plotters' `sans-serif` family (once
/// per process), for other crates' figures; whether text can be drawn.
pub fn register_font() -> bool {
    font_registered()
}

/// The figures [`all`] writes, by file stem, in order (`trajectory` only
/// for a plant with two states or more).
pub const FIGURES: [&str; 4] = ["trajectory", "states", "inputs", "modes"];

/// Writes [`trajectory`] (with two states or more), [`states`], [`inputs`]
/// and [`modes`] as PNG, then as SVG, into `dir` (`<stem>.png`,
/// `<stem>.svg`, stems as [`FIGURES`]).
///
/// # Errors
/// The first [`PlotError`].
pub fn all(
    trace: &Trace,
    labels: &Labels,
    sets: &Sets,
    dir: impl AsRef<Path>,
) -> Result<Vec<Rendered>, PlotError> {
    let dir = dir.as_ref();
    let mut out = Vec::new();
    for ext in ["png", "svg"] {
        if trace.scenario.n() >= 2 {
            out.push(trajectory(trace, labels, sets, dir.join(format!("trajectory.{ext}")))?);
        }
        out.push(states(trace, labels, sets, dir.join(format!("states.{ext}")))?);
        out.push(inputs(trace, labels, sets, dir.join(format!("inputs.{ext}")))?);
        out.push(modes(trace, dir.join(format!("modes.{ext}")))?);
    }
    Ok(out)
}

#[cfg(test)]
mod tests;
